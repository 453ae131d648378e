// Helpers shared by the tests: default preferences and running the binary.
#pragma once
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <dirent.h>
#include <set>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cstdlib>

#include <memory>

#include "uwbsim/params.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim::test {

/// The shipped preferences with overrides, compiled into a scenario.
inline std::shared_ptr<const Scenario> scenario(std::initializer_list<std::string> sets = {}) {
  Params p = load_params_file("conf/parameters.xml");
  for (const std::string& s : sets) apply_override(p, s, "test");
  return compile_scenario(p, "test");
}

/// The shipped preferences with overrides, validated and with the plug-in choices resolved.
inline Params params(std::initializer_list<std::string> sets = {}) { return scenario(sets)->prefs; }

/// Compiles and runs preferences.
inline RunResult run(const Params& p, const RunOptions& o = {}) { return run_scenario(*compile_scenario(p, "test"), o); }

/// Whether a path exists (file or folder).
inline bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

/// Every name in folder d (temporaries included: they are unique, so a test cannot guess them).
inline std::set<std::string> files_in(const std::string& d) {
  std::set<std::string> out;
  if (DIR* dir = ::opendir(d.c_str())) {
    while (const dirent* e = ::readdir(dir))
      if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") out.insert(e->d_name);
    ::closedir(dir);
  }
  return out;
}

struct Proc {
  int status;
  std::string out;  // stdout and stderr together
};

/// The binary under test and the folder it runs from: this build's, unless SWARMULATOR_BIN and
/// SWARMULATOR_ROOT name another (scripts/regressions_vs_old.sh runs these tests on an old build).
inline std::string binary() {
  const char* e = std::getenv("SWARMULATOR_BIN");
  return e && *e ? e : UWBSIM_BINARY;
}
inline std::string source_dir() {
  const char* e = std::getenv("SWARMULATOR_ROOT");
  return e && *e ? e : UWBSIM_SOURCE_DIR;
}

/// Runs the shell command `cmd` (append 2>&1 for stderr): its exit status and output.
inline Proc run_shell(const std::string& cmd) {
  Proc r{-1, ""};
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), f)) > 0) r.out.append(buf.data(), n);
  int st = pclose(f);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// Runs the swarmulator binary with `args` (shell words) from the repository root; with
/// --no-window unless `window`, so ANIMATION=ON builds behave like the others.
inline Proc run_binary(const std::string& args, bool window = false) {
  return run_shell(std::string("cd '") + source_dir() + "' && '" + binary() + "' " + (window ? "" : "--no-window ") +
                   args + " 2>&1");
}

/// The whole content of a file ("" if it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A fresh temporary directory for one test.
inline std::string temp_dir(const std::string& name) {
  std::string d = "/tmp/uwbsim_test_" + name + "_" + std::to_string(::getpid());
  std::string cmd = "rm -rf '" + d + "' && mkdir -p '" + d + "'";
  if (std::system(cmd.c_str()) != 0) return "/tmp";
  return d;
}

}  // namespace uwbsim::test
