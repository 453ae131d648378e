#include "png_read.h"

#include <zlib.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

namespace uwbsim::test {
namespace {

uint32_t be32(const uint8_t* p) { return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3]; }

int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

}  // namespace

bool Image::at(int x, int y, uint8_t& r, uint8_t& g, uint8_t& b) const {
  if (x < 0 || y < 0 || x >= width || y >= height) return false;
  const size_t k = (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)) * 3;
  r = rgb[k];
  g = rgb[k + 1];
  b = rgb[k + 2];
  return true;
}

std::string read_png(const std::string& path, Image& out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "cannot open " + path;
  const std::vector<uint8_t> d((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (d.size() < 8 || std::memcmp(d.data(), sig, 8) != 0) return "no PNG signature";
  std::vector<uint8_t> z;
  bool ihdr = false, iend = false;
  for (size_t p = 8; p + 12 <= d.size();) {
    const uint32_t len = be32(&d[p]);
    if (p + 12 + len > d.size()) return "truncated chunk";
    const std::string type(reinterpret_cast<const char*>(&d[p + 4]), 4);
    const uint8_t* data = &d[p + 8];
    const uLong crc = crc32(crc32(0L, Z_NULL, 0), &d[p + 4], len + 4);
    if (crc != be32(&d[p + 8 + len])) return "bad CRC in " + type;
    if (type == "IHDR") {
      out.width = static_cast<int>(be32(data));
      out.height = static_cast<int>(be32(data + 4));
      if (data[8] != 8 || data[9] != 2 || data[12] != 0) return "not 8-bit RGB non-interlaced";
      ihdr = true;
    } else if (type == "IDAT") {
      z.insert(z.end(), data, data + len);
    } else if (type == "IEND") {
      iend = true;
    }
    p += 12 + len;
  }
  if (!ihdr || !iend) return "missing IHDR or IEND";
  const size_t row = static_cast<size_t>(out.width) * 3;
  std::vector<uint8_t> raw((row + 1) * static_cast<size_t>(out.height));
  uLongf n = raw.size();
  if (uncompress(raw.data(), &n, z.data(), z.size()) != Z_OK || n != raw.size()) return "bad zlib data";
  out.rgb.assign(row * static_cast<size_t>(out.height), 0);
  for (int y = 0; y < out.height; ++y) {
    const uint8_t filter = raw[static_cast<size_t>(y) * (row + 1)];
    const uint8_t* in = &raw[static_cast<size_t>(y) * (row + 1) + 1];
    uint8_t* o = &out.rgb[static_cast<size_t>(y) * row];
    const uint8_t* up = y > 0 ? o - row : nullptr;
    for (size_t x = 0; x < row; ++x) {
      const int a = x >= 3 ? o[x - 3] : 0, b = up ? up[x] : 0, c = (up && x >= 3) ? up[x - 3] : 0;
      int v = in[x];
      switch (filter) {
        case 0: break;
        case 1: v += a; break;
        case 2: v += b; break;
        case 3: v += (a + b) / 2; break;
        case 4: v += paeth(a, b, c); break;
        default: return "bad filter type";
      }
      o[x] = static_cast<uint8_t>(v);
    }
  }
  return "";
}

}  // namespace uwbsim::test
