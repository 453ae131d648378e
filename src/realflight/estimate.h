// One flight's inputs (real or twin, inputs.h) through the agent's EKF (SPEC 4: Ekf::predict, the 2.5-D
// mm_tdoa, robust_update with the preferences' robust mode, optionally the body-frame flow model) and the
// scores of issue 19: horizontal RMSE and NEES at the tag while airborne, the counts, and the TDOA
// residuals against the truth per anchor pair. Summary JSON and the per-step log CSV.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "inputs.h"
#include "uwbsim/scenario.h"

namespace uwbsim::realflight {

struct LogRow {
  double t_s;
  int airborne;
  double true_x_m, true_y_m, est_x_m, est_y_m, pxx, pxy, pyy, vx, vy, bx, by, tag_z_m, true_z_m;
};

/// Residual statistics of one anchor pair (measured - truth model, airborne, impossible values dropped).
struct PairStats {
  int64_t n = 0;
  double median_m = 0, mad_sigma_m = 0, p95_abs_m = 0, mean_m = 0;
  std::vector<double> quantiles_m;  // at 1 %, 2 %, ..., 99 %
};

struct FlightResult {
  std::string flight, source;
  std::string estimator = "uwbsim";  // the preference: the agent's EKF, or crazyflie (crazyflie_replay.h)
  std::string height_source;         // what gave the filter its height
  uint64_t seed = 0;  // twin only
  double rmse_m = 0, nees = 0, p95_err_m = 0, max_err_m = 0, airborne_s = 0, takeoff_s = 0, duration_s = 0;
  int64_t steps = 0, airborne_steps = 0;
  int64_t tdoa_applied = 0, tdoa_rejected = 0, tdoa_downweighted = 0, tdoa_recovered = 0;
  int64_t flow_applied = 0, flow_rejected = 0, flow_dropped = 0;
  int64_t tof_applied = 0, tof_dropped = 0, filter_resets = 0;  // estimator=crazyflie only (ToF, supervisor resets)
  const Inputs* inputs = nullptr;
  std::map<std::string, PairStats> pairs;  // "idA-idB"
  PairStats all_pairs;
  double median_pair_ks = -1;  // filled by callers that compare (not by run)
  std::vector<LogRow> log;
  double wall_s = 0;
};

/// Runs `in` through the EKF of the scenario's preferences. Throws RunDiverged on a non-finite estimate.
FlightResult run_estimator(const Scenario& s, const Inputs& in, bool keep_log);

/// The scores of issue 19, the same for every estimator replayed on a flight (the agent's EKF here, the
/// drone's own filter in crazyflie_replay.cpp): after each of `in`'s steps the estimated tag position and
/// its horizontal covariance against the truth at the tag while airborne (the truth body z > 0.3 m).
class FlightScorer {
 public:
  FlightScorer(const Inputs& in, bool keep_log, FlightResult& r) : in_(in), keep_log_(keep_log), r_(r) {
    r_.flight = in.flight;
    r_.source = in.source;
    r_.inputs = &in;
    r_.takeoff_s = in.takeoff_s;
    r_.height_source = in.height_source;
  }
  /// The estimate after step `st`: `row`'s est_*, covariance, velocity, bias and tag_z_m (its truth
  /// fields are set here). Throws RunDiverged on a non-finite estimate.
  void step(const StepInput& st, LogRow row);
  /// RMSE, NEES, the 95th percentile and maximum of |e|, airborne time, the TDOA residuals per pair.
  /// Throws InputError when no step was airborne.
  void finish();

 private:
  const Inputs& in_;
  bool keep_log_;
  FlightResult& r_;
  double se_ = 0, nees_ = 0, air_s_ = 0;
  std::vector<double> errs_;
};

/// Statistics of a sample (sorts it).
PairStats pair_stats(std::vector<double> r);

std::string result_json(const Scenario& s, const FlightResult& r);
std::string result_log_csv(const FlightResult& r);
std::string result_table(const FlightResult& r);

}  // namespace uwbsim::realflight
