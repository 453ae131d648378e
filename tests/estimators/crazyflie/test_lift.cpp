// The lifting of the 2-D world to the drone's IMU and ToF (src/estimators/crazyflie/lift.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <utility>

#include "estimators/crazyflie/cf_filter.h"
#include "estimators/crazyflie/lift.h"

namespace {

using namespace uwbsim::crazyflie;

TEST(Lift, HoverMeasuresGravityAlongBodyZ) {
  const BodyImu b = lift_imu(0, 0, 0, 0, 0, 0, 9.81);
  EXPECT_DOUBLE_EQ(b.fx_mps2, 0);
  EXPECT_DOUBLE_EQ(b.fy_mps2, 0);
  EXPECT_DOUBLE_EQ(b.fz_mps2, 9.81);
}

TEST(Lift, ThrustOfTheQuadrotorModelIsPureBodyZ) {
  // SPEC 3.1 with z held: a_w = T R e3 - g e3, T = g / (cos phi cos theta): the accelerometer reads T e3.
  for (double roll : {-0.3, 0.0, 0.2})
    for (double pitch : {-0.25, 0.1, 0.35}) {
      const double g = 9.81, T = g / (std::cos(roll) * std::cos(pitch));
      const double ax = std::cos(roll) * std::sin(pitch) * T, ay = -std::sin(roll) * T;
      const BodyImu b = lift_imu(ax, ay, roll, pitch, 0, 0, g);
      EXPECT_NEAR(b.fx_mps2, 0, 1e-12);
      EXPECT_NEAR(b.fy_mps2, 0, 1e-12);
      EXPECT_NEAR(b.fz_mps2, T, 1e-12);
    }
}

TEST(Lift, SpecificForceRotatesBackToTheWorld) {
  const double roll = 0.17, pitch = -0.23, ax = 0.7, ay = -1.3, g = 9.81;
  const BodyImu b = lift_imu(ax, ay, roll, pitch, 0, 0, g);
  double R[9];
  body_to_world(roll, pitch, R);
  const double f[3] = {b.fx_mps2, b.fy_mps2, b.fz_mps2};
  EXPECT_NEAR(R[0] * f[0] + R[1] * f[1] + R[2] * f[2], ax, 1e-12);
  EXPECT_NEAR(R[3] * f[0] + R[4] * f[1] + R[5] * f[2], ay, 1e-12);
  EXPECT_NEAR(R[6] * f[0] + R[7] * f[1] + R[8] * f[2], g, 1e-12);
}

TEST(Lift, BodyRatesOfEulerRatesWithYawHeld) {
  // Integrating w_b reproduces R(t): dR/dt = R [w_b]x, checked by a finite difference.
  const double roll = 0.2, pitch = -0.1, droll = 0.5, dpitch = -0.8, h = 1e-6;
  const BodyImu b = lift_imu(0, 0, roll, pitch, droll, dpitch, 9.81);
  double R0[9], R1[9];
  body_to_world(roll, pitch, R0);
  body_to_world(roll + droll * h, pitch + dpitch * h, R1);
  const double w[3] = {b.wx_radps, b.wy_radps, b.wz_radps};
  const double W[9] = {0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double rw = 0;
      for (int k = 0; k < 3; ++k) rw += R0[3 * i + k] * W[3 * k + j];
      EXPECT_NEAR((R1[3 * i + j] - R0[3 * i + j]) / h, rw, 1e-5) << i << j;
    }
}

TEST(Lift, TofRangeIsTheConesNearestFloorPoint) {
  // Within the cone the vertical ray is among its rays: the height itself.
  EXPECT_DOUBLE_EQ(tof_range_m(1.0, 0, 0), 1.0);
  EXPECT_DOUBLE_EQ(tof_range_m(1.3, 0.05, -0.08), 1.3);  // 5.4 deg of tilt
  // Beyond it: the shortest of the cone's rays (about -z_b, within kTofHalfConeRad) to the floor, searched.
  const double h = 1.2, pi = std::acos(-1.0);
  for (const auto& [roll, pitch] : {std::pair{0.3, 0.2}, std::pair{-0.25, 0.1}, std::pair{0.0, -0.35}}) {
    double R[9];
    body_to_world(roll, pitch, R);
    double best = 1e9;
    for (int i = 0; i <= 100; ++i)
      for (int k = 0; k < 720; ++k) {
        const double a = kTofHalfConeRad * i / 100, b = 2 * pi * k / 720;
        const double d[3] = {std::sin(a) * std::cos(b), std::sin(a) * std::sin(b), -std::cos(a)};
        const double down = -(R[6] * d[0] + R[7] * d[1] + R[8] * d[2]);
        if (down > 0) best = std::min(best, h / down);
      }
    EXPECT_NEAR(tof_range_m(h, roll, pitch), best, 1e-6 * h) << roll << " " << pitch;
    EXPECT_LT(tof_range_m(h, roll, pitch), h / (std::cos(roll) * std::cos(pitch)) - 0.01);  // not the axis's range
  }
}

TEST(Lift, TofRangeIsWhatUpstreamsFilterPredicts) {
  // Upstream's filter, tilted by its gyro to 17 and -12 deg: a ToF reading lifted from its own attitude
  // and height is no innovation (mm_tof.c's model of the sensor is the lift's), so no state moves.
  CfFilter f;
  std::lock_guard<std::mutex> lock(upstream_lock());
  f.init(0, 0, 1.0f, 0, 0, 0.1f, 0.1f, 0);
  ImuSample s{};
  s.acc_g.z = 1.0f;
  s.gyro_dps.x = 85.0f;
  s.gyro_dps.y = -60.0f;
  for (uint32_t ms = 1; ms <= 200; ++ms) {
    f.loop_begin(ms);
    f.imu(s);
    f.loop_end(ms);
  }
  const CfState before = f.state();
  const double pitch = -std::asin(before.R[6]), roll = std::atan2(before.R[7], before.R[8]);
  ASSERT_GT(std::acos(before.R[8]), 0.3);  // well outside the cone
  tofMeasurement_t m{};
  m.distance = static_cast<float>(tof_range_m(before.S[2], roll, pitch));
  m.stdDev = 0.0025f;
  f.tof(m);
  const CfState after = f.state();
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(after.S[i], before.S[i], 2e-6) << i;
  // The axis's range, as the lift read before: a 4 cm innovation at 2.5 mm moves the height by about as much.
  m.distance = static_cast<float>(before.S[2] / before.R[8]);
  f.tof(m);
  EXPECT_GT(std::fabs(f.state().S[2] - before.S[2]), 0.01);
}

}  // namespace
