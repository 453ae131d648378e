// The flight-log CSV (--flight-log): the ground tool's format (scripts/crazyflie/log_flight.py,
// firmware/README.md "Flight log CSV") written for a simulated flight, one row per agent per EKF step,
// with the replay columns filled: what `swarmulator --replay` feeds the estimator (src/replay/).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "../replay/flight_record.h"
#include "outputs.h"
#include "uwbsim/ekf.h"
#include "uwbsim/scenario.h"

namespace uwbsim {

/// Every column, in file order: the simulator's 16 log columns, deck B's (acc, rng0..7, R0..7, counters),
/// then the replay columns (pred_dt_s, tdoa_i, tdoa_j, tdoa_d_m, twr, init_x_m, init_y_m, init_vx_mps, init_vy_mps).
const std::vector<std::string>& flight_log_columns();

/// The number of the replay columns at the end of flight_log_columns().
constexpr int kFlightLogReplayColumns = 9;

/// Writes to a unique temporary through CheckedFile, so a failed run leaves no file: alone, close()
/// renames it into place; as one output of a run's transaction, the transaction's commit does.
class FlightLog {
 public:
  /// `initial`: every agent's filter as agent_init left it (its state goes on the agent's first row).
  FlightLog(const std::string& path, const Scenario& s, const std::vector<Ekf>& initial);
  FlightLog(CheckedFile& file, const Scenario& s, const std::vector<Ekf>& initial);
  /// One epoch's steps, per_agent[id] in tick order each; written in (tick, id) order. Never throws:
  /// a write error is reported by close().
  void write(const std::vector<const std::vector<FlightStep>*>& per_agent);
  /// Finishes the file and renames it into place; throws OutputError (exit 3) on a write error.
  void close();

 private:
  const Scenario& s_;
  std::vector<Ekf> initial_;
  std::vector<bool> started_;
  std::unique_ptr<CheckedFile> own_;
  CheckedFile* f_;
  void header();
  void row(int id, const FlightStep& r);
};

}  // namespace uwbsim
