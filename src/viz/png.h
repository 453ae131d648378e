// Minimal PNG writer (8-bit RGB, no interlace), compressed with zlib.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace uwbsim::viz {

/// Encodes `rgb` (width*height*3 bytes, rows top to bottom) as a PNG file image.
std::vector<uint8_t> encode_png(int width, int height, const std::vector<uint8_t>& rgb);
/// Writes the PNG to `path` through `path.tmp` + rename (nothing half-written).
/// Returns an empty string on success, else what went wrong.
std::string write_png(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);

}  // namespace uwbsim::viz
