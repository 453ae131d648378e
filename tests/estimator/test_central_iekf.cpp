// The joint filter's iterated updates (preference joint_iterations, CentralEkf::set_iterations): with
// k = 1 the EKF bit for bit; with more, an update's mean is the MAP of that update (prior + one scalar
// measurement), where the plain EKF's single linearisation is not.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "estimator/central_ekf.h"
#include "test_util.h"
#include "uwbsim/error.h"

namespace uwbsim {
namespace {

CentralEkf two_agents(int iterations) {
  CentralEkf f(2);
  f.set_iterations(iterations);
  f.init_agent(0, 0.0, 0.0, 0.1, 0.0, 1.5, 0.2, 0.01);  // a wide prior: the range is far from linear over it
  f.init_agent(1, 2.0, 0.5, 0.0, 0.0, 0.3, 0.2, 0.01);
  return f;
}

// The gradient of the update's MAP cost (x - x0)^T P0^-1 (x - x0) / 2 + (z - |p0 - p1|)^2 / (2 r) at x.
double map_gradient_norm(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0, const Eigen::VectorXd& x, double z, double r) {
  const double dx = x(0) - x(6), dy = x(1) - x(7), d = std::hypot(dx, dy);
  Eigen::VectorXd H = Eigen::VectorXd::Zero(12);
  H(0) = dx / d;
  H(1) = dy / d;
  H(6) = -dx / d;
  H(7) = -dy / d;
  const Eigen::VectorXd g = P0.ldlt().solve(x - x0) - H * (z - d) / r;
  return g.norm();
}

TEST(CentralIekf, OneIterationIsTheEkf) {
  CentralEkf a = two_agents(1), b(2);
  b.init_agent(0, 0.0, 0.0, 0.1, 0.0, 1.5, 0.2, 0.01);
  b.init_agent(1, 2.0, 0.5, 0.0, 0.0, 0.3, 0.2, 0.01);
  const EkfNoise q{1e-4, 1e-6};
  for (CentralEkf* f : {&a, &b}) {
    f->predict(0, 0.2, -0.1, 0.004, q);
    f->update_range(0, 1, 3.1, 0.02, 0);
    f->update_tdoa(1, -4, -4, 4, 4, 0.7, 0.2, 0);
  }
  for (int r = 0; r < 12; ++r) EXPECT_EQ(a.x()(r), b.x()(r));
  EXPECT_EQ(a.relinearisations(), 0);
}

TEST(CentralIekf, IteratedRangeUpdateIsTheUpdatesMap) {
  const double z = 3.4, r = 0.01;
  // A TDOA fix first makes agent 0's prior anisotropic, so the range update moves the bearing between the
  // two (with an isotropic relative prior the update moves along u and the EKF is exact).
  CentralEkf ekf = two_agents(1);
  ASSERT_EQ(ekf.update_tdoa(0, -4, 0, 4, 0, 0.5, 0.1, 0), UpdateOutcome::kApplied);
  CentralEkf iekf = ekf;
  iekf.set_iterations(20);
  const Eigen::VectorXd x0 = ekf.x();
  const Eigen::MatrixXd P0 = ekf.P();
  ASSERT_EQ(ekf.update_range(0, 1, z, r, 0), UpdateOutcome::kApplied);
  ASSERT_EQ(iekf.update_range(0, 1, z, r, 0), UpdateOutcome::kApplied);
  EXPECT_GT(iekf.relinearisations(), 0);
  const double g_ekf = map_gradient_norm(x0, P0, ekf.x(), z, r), g_iekf = map_gradient_norm(x0, P0, iekf.x(), z, r);
  EXPECT_LT(g_iekf, 1e-6) << "the iterated update lands on the stationary point";
  EXPECT_GT(g_ekf, 1e3 * g_iekf) << "the EKF's single linearisation does not";
  // The covariance stays symmetric positive definite.
  const Eigen::MatrixXd P = iekf.P();
  EXPECT_EQ((P - P.transpose()).norm(), 0.0);
  EXPECT_GT(P.ldlt().vectorD().minCoeff(), 0.0);
}

TEST(CentralIekf, SecondOrderTermsVanishFarAndMatterNear) {
  // The curvature terms scale as sigma_perp^2 / d and sigma_perp^4 / d^2: nothing at 1 km, much at 0.5 m.
  for (double d : {1000.0, 0.5}) {
    CentralEkf a(2), b(2);
    b.set_second_order(true);
    for (CentralEkf* f : {&a, &b}) {
      f->init_agent(0, 0.0, 0.0, 0.0, 0.0, 0.4, 0.1, 0.01);
      f->init_agent(1, d, 0.0, 0.0, 0.0, 0.4, 0.1, 0.01);
      ASSERT_EQ(f->update_range(0, 1, d + 0.05, 0.0256, 0), UpdateOutcome::kApplied);
    }
    const double dx = std::abs(a.x()(0) - b.x()(0)), dp = std::abs(a.P()(0, 0) - b.P()(0, 0));
    if (d > 10) {
      EXPECT_LT(dx, 1e-2 * std::abs(a.x()(0)));
      EXPECT_LT(dp, 1e-3 * a.P()(0, 0));
    } else {
      EXPECT_GT(b.P()(0, 0), a.P()(0, 0) * 1.2) << "the hidden variance makes the near range count less";
    }
  }
  EXPECT_THROW(test::run(test::params({"joint_second_order=on", "joint_iterations=3"})), InputError);
}

TEST(CentralIekf, PreferenceReachesTheOracleAndCentral) {
  const RunResult a = test::run(test::params({"agents=3", "duration_s=4", "scheme=central", "oracle=on"}));
  const RunResult b = test::run(test::params({"agents=3", "duration_s=4", "scheme=central", "oracle=on", "joint_iterations=5"}));
  EXPECT_NE(a.trace_hash, b.trace_hash) << "central flies on the iterated filter";
  EXPECT_NE(a.oracle_rmse_m, b.oracle_rmse_m);
  const RunResult c = test::run(test::params({"agents=3", "duration_s=4", "scheme=central", "oracle=on", "joint_iterations=1"}));
  EXPECT_EQ(a.trace_hash, c.trace_hash) << "the default is the EKF";
}

}  // namespace
}  // namespace uwbsim
