// Offline replay of a flight-log CSV (`swarmulator --replay FILE`; issue 13 item 5): the tape read
// back. Each agent's logged estimator inputs (initial state, per EKF step the mean accelerometer
// reading and its interval, the TDOA pair, every TWR range with the peer's transmitted estimate and
// covariance) become the EstimatorInput of that step and go through the preferences' estimator
// (src/estimators/, the same step as in a run), so on-board and simulated estimates can be compared.
// A log the simulator wrote (--flight-log) is reproduced bit for bit. Format: firmware/README.md "Flight log CSV".
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "uwbsim/scenario.h"

namespace uwbsim {

/// Throws InputError (exit 2, `where` and the key) unless a flight with these preferences can be
/// written as a flight log and replayed: not a scheme that updates both ends jointly (cross_covariance)
/// or one filter over the swarm (joint), not flow = on (the Flowdeck's frames are not in the format).
void check_replayable(const Scenario& s, const std::string& where);

/// One replayed row: the replayed estimate after the step beside the logged one.
struct ReplayRow {
  double t_s = 0;
  int id = 0;
  int64_t line = 0;  // in the file
  double true_x_m = 0, true_y_m = 0;  // NaN when the log has none (a drone)
  double x_m = 0, y_m = 0, vx_mps = 0, vy_mps = 0, bx_mps2 = 0, by_mps2 = 0, pxx = 0, pxy = 0, pyy = 0;
  bool have_logged = false;  // the log carries the estimate of this step (est_*, p*_m2)
  double logged_x_m = 0, logged_y_m = 0, logged_pxx = 0, logged_pxy = 0, logged_pyy = 0;
  bool identical = false;  // replayed x, y, vx, vy, pxx, pxy, pyy equal to the logged ones bit for bit
};

struct ReplayAgent {
  int id = 0;
  int64_t rows = 0, identical_rows = 0, compared_rows = 0, predictions = 0;
  int64_t tdoa_applied = 0, tdoa_rejected = 0, twr_applied = 0, twr_rejected = 0, twr_skipped = 0;
  double max_abs_diff_pos_m = 0, max_abs_diff_cov_m2 = 0;  // replayed vs logged, over the compared rows
};

struct ReplayResult {
  std::string file;
  std::vector<ReplayRow> rows;      // file order
  std::vector<ReplayAgent> agents;  // the agents in the file, by id
};

/// Replays `path` with the preferences of `s` (anchors, sigmas, gates, robust settings, scheme, EKF
/// noise and initial sigmas). Bad files throw InputError naming file:line and the column.
ReplayResult replay_flight_log(const Scenario& s, const std::string& path);

/// The replayed estimates as CSV: the simulator's 16 log columns, then the logged estimate beside them
/// (logged_est_x_m, logged_est_y_m, logged_pxx_m2, logged_pxy_m2, logged_pyy_m2) and `identical`.
std::string replay_csv(const ReplayResult& r);
/// The per-agent comparison as JSON.
std::string replay_summary_json(const ReplayResult& r);
/// The per-agent comparison as a table for stdout.
std::string replay_table(const ReplayResult& r);

}  // namespace uwbsim
