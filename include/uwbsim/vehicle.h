// Vehicle plug-in interface (AGENT= build flag; folders under src/agents/).
// A vehicle takes a desired horizontal acceleration each tick and advances
// its true state by one simulation step.
#pragma once
#include "uwbsim/rng.h"

namespace uwbsim {

struct Params;

/// True state seen from outside: what the accelerometer and the radios measure.
struct Kinematics {
  double x_m = 0, y_m = 0, vx_mps = 0, vy_mps = 0;
  double ax_mps2 = 0, ay_mps2 = 0;  // acceleration applied during the last step
  double roll_rad = 0, pitch_rad = 0;
};

class Vehicle {
 public:
  virtual ~Vehicle() = default;
  /// Places the vehicle level with the given position and velocity.
  virtual void reset(double x_m, double y_m, double vx_mps, double vy_mps) {
    k_ = Kinematics{};
    k_.x_m = x_m;
    k_.y_m = y_m;
    k_.vx_mps = vx_mps;
    k_.vy_mps = vy_mps;
  }
  /// One tick of length dt toward the commanded acceleration; `noise` draws the actuator noise.
  virtual void step(double ax_cmd_mps2, double ay_cmd_mps2, Rng& noise) = 0;
  const Kinematics& kin() const { return k_; }

 protected:
  Kinematics k_;
};

}  // namespace uwbsim
