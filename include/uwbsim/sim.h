// Running one scenario: the entry point shared by the command line, the batch
// runner and the tests.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "uwbsim/params.h"

namespace uwbsim {

struct AgentResult {
  int id = 0;
  double rmse_m = 0, nees = 0;
  int64_t samples = 0;
  int64_t tdoa_applied = 0, tdoa_rejected = 0, twr_applied = 0, twr_rejected = 0, twr_skipped = 0;
};

struct RunResult {
  int agents = 0;
  std::string scheme, coverage, engine;
  double ranging_hz = 0;
  uint64_t seed = 0;
  double sim_time_s = 0, rmse_m = 0, nees = 0, wall_s = 0;
  int64_t rejected_updates = 0;
  uint64_t trace_hash = 0;
  std::vector<AgentResult> per_agent;
};

/// A read-only view of one agent for observers (animation, telemetry).
struct AgentView {
  int id;
  double true_x_m, true_y_m, est_x_m, est_y_m, sp_x_m, sp_y_m, pxx, pxy, pyy;
  int last_peer;  // peer of the latest TWR update, -1 if none this epoch
};
/// Observers are called between epochs on one thread; they only read.
using EpochObserver = std::function<void(int64_t tick, const std::vector<AgentView>& agents)>;

struct RunOptions {
  std::string log_path;        // CSV log, empty = none
  EpochObserver observer;      // optional
};

/// Runs one scenario with p.engine. Throws InputError for bad trajectory files.
RunResult run_scenario(const Params& p, const RunOptions& opt = {});

}  // namespace uwbsim
