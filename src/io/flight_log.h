// The flight-log CSV (--flight-log): the ground tool's format (scripts/crazyflie/log_flight.py,
// firmware/README.md "Flight log CSV") written for a simulated flight, one row per agent per EKF step
// (the tape, src/estimators/tape.h),
// with the replay columns filled: what `swarmulator --replay` feeds the estimator (src/replay/).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "../estimators/tape.h"
#include "outputs.h"
#include "uwbsim/sim.h"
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
  /// Alone: close() renames the file into place.
  FlightLog(const std::string& path, const Scenario& s);
  /// One output of a run's transaction: its commit places the file.
  FlightLog(CheckedFile& file, const Scenario& s);
  /// Every agent's initial estimate (est_x_m, est_y_m, est_vx_mps, est_vy_mps of its start): it goes
  /// on the agent's first row.
  void start(const std::vector<AgentView>& agents);
  /// One epoch's tape, per_agent[id] in tick order each; written in (tick, id) order. Never throws:
  /// a write error is reported by close().
  void write(const SwarmTape& per_agent);
  /// Finishes the file and renames it into place; throws OutputError (exit 3) on a write error.
  void close();

 private:
  const Scenario& s_;
  std::vector<AgentView> initial_;
  std::vector<bool> started_;
  std::unique_ptr<CheckedFile> own_;
  CheckedFile* f_;
  void header();
  void row(int id, const TapeStep& r);
};

}  // namespace uwbsim
