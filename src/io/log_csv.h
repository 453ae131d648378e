// CSV log (SPEC 8 --log): a header row, then one row per agent per sample.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "uwbsim/params.h"
#include "uwbsim/sim.h"
#include "outputs.h"

namespace uwbsim {

/// Writes to a unique temporary beside the path (CheckedFile), so a failed run leaves no half log.
/// Every write is checked; a failure (disk full) is kept and thrown by close() or by the commit.
class CsvLog {
 public:
  /// Alone: close() renames the log into place.
  CsvLog(const std::string& path, const Params& p);
  /// One output of a run's transaction: close() completes nothing, the transaction's commit does.
  CsvLog(CheckedFile& file, const Params& p);
  /// Never throws: a write error is reported by close().
  void write(const std::vector<SampleView>& rows, double sim_hz);
  /// Finishes the file and renames it into place; throws OutputError (exit 3) on a write error.
  void close();
  /// `run.csv` -> `run.params.xml`: where the resolved preferences of the log go.
  static std::string params_path(const std::string& log_path);

 private:
  std::unique_ptr<CheckedFile> own_;
  CheckedFile* f_;
  void header(const std::string& path, const Params& p);
};

}  // namespace uwbsim
