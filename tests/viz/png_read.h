// A small PNG reader for the tests (8-bit RGB, no interlace), independent of the writer.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace uwbsim::test {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // rows top to bottom
  bool at(int x, int y, uint8_t& r, uint8_t& g, uint8_t& b) const;
};

/// Decodes a PNG file; returns an empty string or what is wrong with it.
std::string read_png(const std::string& path, Image& out);

}  // namespace uwbsim::test
