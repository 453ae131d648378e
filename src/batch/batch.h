// The in-process batch runner behind scripts/sweep.sh: a job table (one run per
// row, one preference key per column) run on J worker threads, one serial-engine
// run per worker, with one results row appended and flushed per finished run.
#pragma once
#include <cstdint>
#include <cstdio>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "uwbsim/params.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim::batch {

/// What every run starts from: a preferences file, then --set overrides.
struct BaseConfig {
  std::string conf = "conf/parameters.xml";
  std::vector<std::string> sets;
};

/// A validated job table. `rows[i]` holds one value per column, as written.
struct JobTable {
  std::vector<std::string> columns;  // preference keys
  std::vector<std::vector<std::string>> rows;
  std::vector<double> cost;  // relative run cost (for scheduling and the ETA)
  std::vector<std::string> inputs;  // the trajectory files the runs read (sorted)
  bool smoother = false;  // some run (or the base) has reference=smoother: the smoother columns too
  bool oracle = false;  // some run (or the base) has oracle=on: the table carries the oracle columns
};

/// The result columns that follow the job columns (SPEC 8). With `oracle` (a table in which some run has
/// oracle=on), oracle_rmse_m, oracle_nees, oracle_rejected, bound_m and rmse_over_bound follow
/// rejected_updates; a table without them keeps the old layout, so old tables stay readable and resumable.
/// With `smoother` (some run has reference=smoother, SPEC 5.3), smoother_rmse_m, smoother_nees,
/// smoother_iterations and smoother_converged follow (after the oracle's columns when both are there).
std::vector<std::string> result_columns(bool oracle = false, bool smoother = false);

/// Loads the base preferences (file + overrides). Throws InputError.
Params load_base(const BaseConfig& base);

/// The compiled scenario of one job: base, then engine=serial, then the job's columns.
/// Throws InputError naming `name` (the table), the row and its values.
std::shared_ptr<const Scenario> job_scenario(const Params& base, const JobTable& t, size_t row, const std::string& name);

/// Reads a job table (CSV, header of preference keys, one run per row; blank
/// lines and '#' comment lines skipped) and validates every row against the
/// preference table, including cross-field rules and the trajectory files.
/// Throws InputError naming `name`, the line and the key.
JobTable read_jobs(std::istream& in, const std::string& name, const Params& base);

/// True if a result of the run (the scheme's, or the oracle's and bound's with oracle=on) is not a
/// finite number (unstable gains): its row says 'diverged'.
bool diverged(const RunResult& r);

/// One results row: the job's values, then rmse_m, nees, rejected_updates, [with `oracle_columns`:
/// oracle_rmse_m, oracle_nees, oracle_rejected, bound_m, rmse_over_bound, empty for a run with oracle=off,]
/// wall_s, trace_hash, status (ok|diverged; a diverged run has no result values) and row_crc.
std::string result_row(const std::vector<std::string>& values, const RunResult& r, bool oracle_columns = false,
                       bool smoother_columns = false);

struct RunnerOptions {
  int threads = 1;
  bool progress = false;      // draw a progress bar with ETA
  bool progress_tty = false;  // redraw in place (else one line every ~10 s)
  size_t done_before = 0;     // runs of the grid already in the table (resume), for the bar
  std::string out_name = "standard output";  // the results table, as messages name it
};

/// Runs every job on `threads` workers, heaviest first, appending each finished
/// row to `out` (fflush per row). Stops at the first failing run and rethrows its
/// error after the running ones finished; a row that cannot be written is an OutputError naming
/// opt.out_name and the system's reason (exit status 3). Returns the number of rows written.
size_t run_jobs(const Params& base, const JobTable& t, const RunnerOptions& opt, std::FILE* out, std::FILE* progress);

}  // namespace uwbsim::batch
