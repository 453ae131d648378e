// The attitude the drone itself could have had (issue 19, docs/real_flights.md "Attitude"): a Mahony
// complementary filter on the IMU alone, as the Crazyflie's sensfusion6 runs one (Mahony, Hamel, Pflimlin,
// IEEE TAC 2008; the firmware's gains 2 Kp = 0.8, 2 Ki = 0.002). Written afresh from the paper's update:
// the gyro rate is corrected by Kp e + Ki int e, e = a_meas/|a| x v_pred (the predicted "up" in the body
// frame), and the quaternion integrated over dt. Yaw has no reference: it starts at 0 (the Crazyflie is
// placed facing +x) and drifts with the uncompensated gyro bias.
#pragma once
#include "flight.h"

namespace uwbsim::realflight {

struct MahonyGains {
  double two_kp = 0.8;    // sensfusion6.c: TWO_KP_DEF = 2 * 0.4
  double two_ki = 0.002;  // sensfusion6.c: TWO_KI_DEF = 2 * 0.001
};

class Mahony {
 public:
  explicit Mahony(MahonyGains g = {}) : g_(g) {}
  /// Roll and pitch from a specific-force reading at rest, yaw 0.
  void init_from_accel(const Vec3& acc_mps2);
  /// One IMU sample: body rates (rad/s, bias removed) and specific force over dt.
  void update(const Vec3& gyro_radps, const Vec3& acc_mps2, double dt_s);
  const Quat& q() const { return q_; }

 private:
  MahonyGains g_;
  Quat q_;
  Vec3 integral_;
};

/// The yaw angle (rad) of q.
double yaw_of(const Quat& q);
/// cos(roll) cos(pitch) of q: the vertical component of the body z axis (R22).
double r22_of(const Quat& q);

}  // namespace uwbsim::realflight
