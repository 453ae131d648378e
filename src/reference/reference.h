// The reference estimators beside a run (SPEC 5.1; preference `oracle`): the joint filter as an
// oracle on the very tape the agents' estimators consumed (src/estimators/tape.h), not steering, and
// the PCRB along the true trajectory with the measurements actually received. Neither steers anyone:
// the oracle reads the tape in the serial part of each epoch, so turning it on changes no bit of the
// scheme's own results or trace_hash.
#pragma once
#include <cstdint>
#include <vector>

#include "../beacons/central/joint_filter.h"
#include "../estimator/pcrb.h"
#include "../estimators/tape.h"
#include "../metrics/metrics.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim {

class Reference {
 public:
  /// Starts from the agents' own initial estimates and covariances (the same draws their filters got).
  Reference(const Scenario& s, const std::vector<Ekf>& initial);
  /// Consumes one epoch of every agent's tape (all agents share the EKF ticks).
  void epoch(const SwarmTape& tape);
  /// Adds oracle_rmse_m, oracle_nees, bound_m and rmse_over_bound (swarm and per agent) to `r`.
  void fill(RunResult& r) const;
  /// Counters of measurements the oracle or the bound could not use (reported, never silent).
  int64_t oracle_rejected() const { return joint_.rejected(); }

 private:
  const Scenario& s_;
  double twr_sd_m_;  // the generator's range noise (twr_noise_law), once
  JointFilter joint_;
  Pcrb bound_;
  EkfNoise q_true_;
  std::vector<ErrorStats> err_;
  std::vector<const EstimatorInput*> inputs_;
};

}  // namespace uwbsim
