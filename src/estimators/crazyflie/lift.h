// What the drone senses of the 2-D world (estimator=crazyflie, SPEC 4.1). The simulator's vehicle
// flies at a held height with yaw 0, tilted by roll phi and pitch theta (SPEC 3.1: thrust along
// R e3, R = Ry(theta) Rx(phi)). Its IMU measures, in the body frame,
//   specific force  f_b = R^T (a_w + g e3),   a_w = (ax, ay, 0) (z held),
//   body rates      w_b = (phi', cos(phi) theta', -sin(phi) theta')   (ZYX Euler rates, psi' = 0),
// and its VL53L1x the range to the nearest floor point within its measurement cone about the body z axis.
#pragma once

namespace uwbsim::crazyflie {

struct BodyImu {
  double fx_mps2, fy_mps2, fz_mps2;  // specific force, body frame
  double wx_radps, wy_radps, wz_radps;
};

/// f_b and w_b from the world-frame horizontal acceleration (as the accelerometer model gives it:
/// truth, noise and bias), the tilt and its mean rates over the sample.
BodyImu lift_imu(double ax_mps2, double ay_mps2, double roll_rad, double pitch_rad, double roll_rate_radps,
                 double pitch_rate_radps, double g_mps2);

/// Half-angle of the VL53L1x's measurement cone: upstream's mm_tof.c models the reading as the floor point
/// nearest the sensor within a 15 deg cone about the body z axis (the model of the Lund thesis it cites).
inline constexpr double kTofHalfConeRad = 7.5 * 3.14159265358979323846 / 180.0;

/// The ToF's range at height h over the flat floor under tilt: the cone's nearest floor point,
/// h / cos(max(0, alpha - kTofHalfConeRad)), alpha = acos(cos(phi) cos(theta)) the body z axis's angle from
/// the vertical. (The range along the axis alone, h / cos(alpha), reads 5.5 cm long at the 25 deg the
/// controller reaches: 22 sigma of the sensor's noise at 1 m, which upstream's filter, modelling the cone,
/// takes as a height error and carries into the tilt and velocity.)
double tof_range_m(double height_m, double roll_rad, double pitch_rad);

/// The world-frame rotation of the body (R = Ry(theta) Rx(phi), row-major), for tests.
void body_to_world(double roll_rad, double pitch_rad, double R[9]);

}  // namespace uwbsim::crazyflie
