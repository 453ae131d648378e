// Small text helpers shared by the preference parsers (core/params.cpp, core/obstacles_text.cpp,
// io/params_file.cpp, radio/channel/obstacles.cpp) and the CSV readers (realflight/flight.cpp,
// errors/persistent_errors.cpp, replay/replay.cpp).
#pragma once
#include <string>
#include <vector>

namespace uwbsim {

/// `s` without leading and trailing blanks (space, tab, CR, LF).
inline std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

/// The fields of one CSV line split at every comma, as they are (no quoting, no trimming):
/// "a,,b" gives three fields, "" one empty field.
inline std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> f;
  size_t b = 0;
  for (;;) {
    const size_t e = line.find(',', b);
    f.push_back(line.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) return f;
    b = e + 1;
  }
}

}  // namespace uwbsim
