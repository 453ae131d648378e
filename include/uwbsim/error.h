// Input errors: everything a user can get wrong at the edge (XML, trajectory
// files, command line) is reported as an InputError and exits with status 2.
#pragma once
#include <stdexcept>
#include <string>

namespace uwbsim {

/// Bad user input. `where` names the file and line (or "command line"),
/// `key` the preference/option, `expected` what would have been accepted.
class InputError : public std::runtime_error {
 public:
  InputError(std::string where, std::string key, std::string what_was_wrong, std::string expected)
      : std::runtime_error(format(where, key, what_was_wrong, expected)) {}

 private:
  static std::string format(const std::string& where, const std::string& key, const std::string& wrong,
                            const std::string& expected) {
    std::string s = where;
    if (!key.empty()) s += ": '" + key + "'";
    s += ": " + wrong;
    if (!expected.empty()) s += " (expected " + expected + ")";
    return s;
  }
};

/// Exit status for bad input (SPEC §8).
constexpr int kExitBadInput = 2;

}  // namespace uwbsim
