// The lifting of the 2-D world to the drone's IMU and ToF (src/estimators/crazyflie/lift.h).
#include <gtest/gtest.h>

#include <cmath>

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

TEST(Lift, TofRangeAlongTheTiltedBodyAxis) {
  EXPECT_DOUBLE_EQ(tof_range_m(1.0, 0, 0), 1.0);
  EXPECT_NEAR(tof_range_m(1.0, 0.3, 0.2), 1.0 / (std::cos(0.3) * std::cos(0.2)), 1e-15);
}

}  // namespace
