// The tape: what one agent's estimator consumed at one EKF tick (EstimatorInput) and the estimate
// after the step. The agents write it when something reads it (the oracle, a flight log); the
// oracle is the joint filter on the tape (src/reference/), the flight log is the tape written
// (src/io/flight_log.h) and the replay is the tape read back (src/replay/).
#pragma once
#include <vector>

#include "estimator.h"

namespace uwbsim {

struct TapeStep {
  EstimatorInput input;
  // After the step:
  double est_x_m = 0, est_y_m = 0, est_vx_mps = 0, est_vy_mps = 0, bias_x_mps2 = 0, bias_y_mps2 = 0;
  double pxx = 0, pxy = 0, pyy = 0, sp_x_m = 0, sp_y_m = 0;
  int in_zone = 0;
};

/// Every agent's tape of the current epoch, in id order (all agents share the EKF ticks).
using SwarmTape = std::vector<const std::vector<TapeStep>*>;

}  // namespace uwbsim
