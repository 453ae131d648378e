// Controller plug-in interface (CONTROLLER= build flag; folders under
// src/controllers/). A controller owns the agent's estimator and turns the
// estimate and a trajectory set-point into a desired acceleration.
#pragma once
#include "uwbsim/ekf.h"
#include "uwbsim/trajectory.h"

namespace uwbsim {

class Controller {
 public:
  virtual ~Controller() = default;
  /// The agent's estimator; the engine feeds it accelerometer and radio data.
  virtual Ekf& estimator() = 0;
  virtual const Ekf& estimator() const = 0;
  /// Outer loop (control_hz): set-point and current estimate -> desired acceleration.
  virtual void command(const TrajSample& setpoint, double dt_s, double& ax_mps2, double& ay_mps2) = 0;
};

}  // namespace uwbsim
