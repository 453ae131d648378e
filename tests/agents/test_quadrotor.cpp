// Quadrotor dynamics (SPEC 3.1) and its attitude loop (SPEC 3.2 inner loop).
#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"
#include "uwbsim/plugins.h"

namespace uwbsim {
namespace {

std::unique_ptr<Vehicle> quad(const Params& p) { return plugins().vehicles.at("quadrotor")(p); }

TEST(Quadrotor, HoverHoldsWithoutNoise) {
  Params p = test::params({"torque_noise_sigma=0"});
  auto v = quad(p);
  v->reset(1.0, -2.0, 0.0, 0.0);
  Rng rng(1, 0, Purpose::kTorqueNoise);
  for (int t = 0; t < 10 * p.sim_hz; ++t) v->step(0.0, 0.0, rng);
  EXPECT_NEAR(v->kin().x_m, 1.0, 1e-12);
  EXPECT_NEAR(v->kin().y_m, -2.0, 1e-12);
  EXPECT_NEAR(v->kin().roll_rad, 0.0, 1e-15);
}

TEST(Quadrotor, HoverWithTorqueNoiseStaysLevel) {
  Params p = test::params();  // sigma = 0.005 on U2, U3
  auto v = quad(p);
  v->reset(0, 0, 0, 0);
  Rng rng(7, 0, Purpose::kTorqueNoise);
  double max_tilt = 0;
  for (int t = 0; t < 10 * p.sim_hz; ++t) {
    v->step(0.0, 0.0, rng);
    max_tilt = std::max({max_tilt, std::fabs(v->kin().roll_rad), std::fabs(v->kin().pitch_rad)});
  }
  EXPECT_LT(max_tilt, 0.05);  // the attitude loop rejects the noise (a few hundredths of a rad at most)
  EXPECT_GT(max_tilt, 1e-4);  // and the noise is really there
}

// Step in desired roll with a critically damped attitude loop (kp = w^2, kd = 2 w):
// phi(t) = phi_d (1 - (1 + w t) e^{-w t}). Measures the integration error at 1 kHz.
TEST(Quadrotor, RollStepMatchesAnalyticResponse) {
  const double w = 20.0, phi_d = 0.1;
  Params p = test::params({"torque_noise_sigma=0", "att_kp=400", "att_kd=40", "att_ki=0"});
  auto v = quad(p);
  v->reset(0, 0, 0, 0);
  Rng rng(1, 0, Purpose::kTorqueNoise);
  const double ay_cmd = -p.gravity_mps2 * std::tan(phi_d);  // inverts to roll_d = phi_d
  double max_err = 0, vy = 0;
  const double dt = p.dt_s();
  for (int k = 1; k <= p.sim_hz; ++k) {
    const double roll_before = v->kin().roll_rad;
    v->step(0.0, ay_cmd, rng);
    const double t = k * dt;
    const double phi = phi_d * (1 - (1 + w * t) * std::exp(-w * t));
    max_err = std::max(max_err, std::fabs(v->kin().roll_rad - phi));
    // y'' = -g tan(phi) / cos(theta) with theta = 0, phi at the start of the tick.
    EXPECT_NEAR(v->kin().ay_mps2, -p.gravity_mps2 * std::tan(roll_before), 1e-12);
    EXPECT_NEAR(v->kin().ax_mps2, 0.0, 1e-15);
    vy += v->kin().ay_mps2 * dt;
  }
  EXPECT_NEAR(v->kin().vy_mps, vy, 1e-9);
  // First-order integration of a 20 rad/s loop at 1 kHz: the error stays below 1 % of the step.
  EXPECT_LT(max_err, 0.01 * phi_d) << "max |phi - phi_analytic| = " << max_err;
}

TEST(Quadrotor, TiltIsLimited) {
  Params p = test::params({"torque_noise_sigma=0", "max_tilt_deg=10"});
  auto v = quad(p);
  v->reset(0, 0, 0, 0);
  Rng rng(1, 0, Purpose::kTorqueNoise);
  for (int k = 0; k < 2 * p.sim_hz; ++k) v->step(100.0, 0.0, rng);
  EXPECT_NEAR(v->kin().pitch_rad, 10.0 * M_PI / 180.0, 1e-4);
}

TEST(PointMass, FollowsTheCommandExactly) {
  Params p = test::params();
  auto v = plugins().vehicles.at("pointmass")(p);
  v->reset(0, 0, 1.0, 0);
  Rng rng;
  for (int k = 0; k < p.sim_hz; ++k) v->step(0.0, 2.0, rng);
  EXPECT_NEAR(v->kin().x_m, 1.0, 1e-9);
  EXPECT_NEAR(v->kin().y_m, 1.0, 1e-9);  // 0.5 * 2 * 1^2, exact for constant acceleration
  EXPECT_NEAR(v->kin().vy_mps, 2.0, 1e-9);
}

}  // namespace
}  // namespace uwbsim
