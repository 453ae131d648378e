// The smoother beside a run (SPEC 5.3; preference `reference=smoother`): it reads the very tape the
// oracle and the flight log read (src/estimators/tape.h: each agent's EstimatorInput of every EKF
// tick, i.e. its accelerometer mean, TDOA pair and TWR ranges as its filter got them, and the truth),
// keeps the measurements for the whole run, and at the end solves the batch MAP problem (smoother.h)
// and adds smoother_rmse_m and smoother_nees to the results. Like the oracle it steers no one and
// reads the tape in the serial part of each epoch, so it changes no bit of the scheme's results.
#pragma once
#include <cstdint>
#include <vector>

#include "../../estimators/tape.h"
#include "smoother.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim {

class SmootherReference {
 public:
  /// Starts from the agents' own initial estimates and covariances (the oracle's prior).
  SmootherReference(const Scenario& s, const std::vector<Ekf>& initial);
  /// Keeps what it needs of one epoch of every agent's tape (all agents share the EKF ticks).
  void epoch(const SwarmTape& tape);
  /// Solves and adds the smoother's keys (swarm and per agent) to `r`.
  void fill(RunResult& r) const;

 private:
  const Scenario& s_;
  SmootherProblem prob_;
  std::vector<double> truth_;  // ticks x agents x (x, y)
};

}  // namespace uwbsim
