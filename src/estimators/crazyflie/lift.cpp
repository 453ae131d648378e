#include "lift.h"

#include <algorithm>
#include <cmath>

namespace uwbsim::crazyflie {

void body_to_world(double roll_rad, double pitch_rad, double R[9]) {
  const double cf = std::cos(roll_rad), sf = std::sin(roll_rad), ct = std::cos(pitch_rad), st = std::sin(pitch_rad);
  // Ry(theta) Rx(phi)
  const double r[9] = {ct, st * sf, st * cf, 0, cf, -sf, -st, ct * sf, ct * cf};
  for (int i = 0; i < 9; ++i) R[i] = r[i];
}

BodyImu lift_imu(double ax_mps2, double ay_mps2, double roll_rad, double pitch_rad, double roll_rate_radps,
                 double pitch_rate_radps, double g_mps2) {
  double R[9];
  body_to_world(roll_rad, pitch_rad, R);
  const double w[3] = {ax_mps2, ay_mps2, g_mps2};  // a_w + g e3
  BodyImu b{};
  b.fx_mps2 = R[0] * w[0] + R[3] * w[1] + R[6] * w[2];  // R^T w
  b.fy_mps2 = R[1] * w[0] + R[4] * w[1] + R[7] * w[2];
  b.fz_mps2 = R[2] * w[0] + R[5] * w[1] + R[8] * w[2];
  b.wx_radps = roll_rate_radps;
  b.wy_radps = std::cos(roll_rad) * pitch_rate_radps;
  b.wz_radps = -std::sin(roll_rad) * pitch_rate_radps;
  return b;
}

double tof_range_m(double height_m, double roll_rad, double pitch_rad) {
  // The body z axis is acos(R22) from the vertical; the cone's ray nearest the vertical is kTofHalfConeRad
  // closer (the vertical itself once the tilt is inside the cone).
  const double tilt = std::acos(std::clamp(std::cos(roll_rad) * std::cos(pitch_rad), -1.0, 1.0));
  return height_m / std::cos(std::max(0.0, tilt - kTofHalfConeRad));
}

}  // namespace uwbsim::crazyflie
