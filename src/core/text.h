// Small text helpers shared by the preference parsers (core/params.cpp, core/obstacles_text.cpp,
// io/params_file.cpp, radio/channel/obstacles.cpp).
#pragma once
#include <string>

namespace uwbsim {

/// `s` without leading and trailing blanks (space, tab, CR, LF).
inline std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

}  // namespace uwbsim
