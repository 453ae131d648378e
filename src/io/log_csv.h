// CSV log (SPEC 8 --log): a header row, then one row per agent per sample.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "../engine/world.h"

namespace uwbsim {

/// Writes to `<path>.tmp` and renames on close(), so a failed run leaves no half log.
class CsvLog {
 public:
  CsvLog(const std::string& path, const Params& p);
  ~CsvLog();
  void write(const std::vector<LogRow>& rows, double sim_hz);
  void close();
  /// `run.csv` -> `run.params.xml`: where the resolved preferences of the log go.
  static std::string params_path(const std::string& log_path);

 private:
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
};

}  // namespace uwbsim
