// scheme=ci (mm_twr_ci, uwb_ci_omega): the split covariance intersection of the filter with a peer range, against
// the information form of Julier & Uhlmann (2001), and its consistency where the two estimates' errors correlate.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>

#include "uwbsim/ekf.h"
#include "uwbsim/measurement.h"

namespace uwbsim {
namespace {

Ekf::Mat random_spd(std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  Ekf::Mat a;
  for (int i = 0; i < Ekf::kN; ++i)
    for (int j = 0; j < Ekf::kN; ++j) a(i, j) = 0.3 * n01(rng);
  return a * a.transpose() + 0.02 * Ekf::Mat::Identity();
}

// A range's noise: the part fresh to it (the TWR's) and the peer's along the line of sight.
struct RangeNoise {
  double fresh_m2, peer_m2;
};
RangeNoise draw_noise(std::mt19937_64& rng, std::normal_distribution<double>& n01) {
  const double fresh = 0.005 + 0.02 * std::abs(n01(rng));
  return {fresh, 0.05 * std::abs(n01(rng))};
}

// One ci fusion as the estimator does it (src/estimators/uwbsim/uwbsim.cpp): the Kalman form, then P / omega.
bool fuse_ci(Ekf& e, double peer_x, double peer_y, double z, double r, double var_fresh, double* omega = nullptr) {
  auto m = mm_twr(e.x(), peer_x, peer_y, z, r);
  if (!m) return false;
  const auto w = mm_twr_ci(e, *m, var_fresh);
  if (!w) return false;
  if (e.update(m->innovation, m->H, m->r, 0.0) != UpdateOutcome::kApplied) return false;
  e.inflate_covariance(1.0 / *w);
  if (omega) *omega = *w;
  return true;
}

TEST(MmTwrCi, IsTheInformationFormOfSplitCovarianceIntersection) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  int fused = 0;
  for (int k = 0; k < 200; ++k) {
    Ekf e;
    Ekf::Vec x;
    for (int i = 0; i < Ekf::kN; ++i) x(i) = n01(rng);
    const Ekf::Mat P = random_spd(rng);
    e.set(x, P);
    const double px = x(0) + 3 * n01(rng), py = x(1) + 3 * n01(rng);
    const auto [vf, vp] = draw_noise(rng, n01);
    const double d = std::hypot(x(0) - px, x(1) - py), z = d + 0.2 * n01(rng);
    double w = 1;
    if (!fuse_ci(e, px, py, z, vf + vp, vf, &w)) continue;
    ++fused;
    // P+^-1 = omega P^-1 + H^T H / r, x+ = P+ (omega P^-1 x + H^T (z - h(x) + H x) / r), r = vf + vp / (1 - omega)
    const double r = vf + vp / (1 - w);
    Ekf::Row H = Ekf::Row::Zero();
    H(0) = (x(0) - px) / d;
    H(1) = (x(1) - py) / d;
    const Ekf::Mat Pi = P.inverse();
    const Ekf::Mat info = w * Pi + H.transpose() * H / r;
    const Ekf::Mat Pplus = info.inverse();
    const Ekf::Vec xplus = Pplus * (w * Pi * x + H.transpose() * ((z - d + (H * x)(0, 0)) / r));
    EXPECT_LT((e.P() - Pplus).cwiseAbs().maxCoeff(), 1e-9 * Pplus.cwiseAbs().maxCoeff()) << k;
    EXPECT_LT((e.x() - xplus).cwiseAbs().maxCoeff(), 1e-9 * (1 + xplus.cwiseAbs().maxCoeff())) << k;
  }
  EXPECT_GT(fused, 100);
}

// omega against a grid of det(P+) from the information form, with the filter's own 6x6 P.
TEST(MmTwrCi, OmegaMinimisesTheDeterminantOfTheIntersection) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  int fused = 0;
  for (int k = 0; k < 100; ++k) {
    Ekf e;
    Ekf::Vec x = Ekf::Vec::Zero();
    const Ekf::Mat P = random_spd(rng);
    e.set(x, P);
    const auto [vf, vp] = draw_noise(rng, n01);
    auto m = mm_twr(e.x(), 3 * n01(rng), 3 * n01(rng), 2.0, vf + vp);
    ASSERT_TRUE(m);
    ScalarMeasurement mc = *m;
    const auto w = mm_twr_ci(e, mc, vf);
    const Ekf::Mat Pi = P.inverse();
    auto det_at = [&](double om) { return (om * Pi + m->H.transpose() * m->H / (vf + vp / (1 - om))).inverse().determinant(); };
    double best = P.determinant();
    for (int i = 1; i < 2000; ++i) best = std::min(best, det_at(i / 2000.0));
    const double got = w ? det_at(*w) : P.determinant();
    EXPECT_LE(got, best * (1 + 1e-6)) << k;
    fused += w.has_value();
  }
  EXPECT_GT(fused, 50);
}

// Two filters whose position errors are fully correlated (the peer's is 0.3 of ours, as earlier exchanges make
// them alike): the range's innovation sees only 0.7 of the error, so CU (R = sigma^2 + S(P_j), independent)
// shrinks P more than the error and is over-confident; the intersection must bound the error whatever the
// correlation: E[e+^T P+^-1 e+] <= 6. 20,000 draws: the mean's sampling error is ~0.03.
TEST(MmTwrCi, BoundsTheErrorWhereCuIsOverConfident) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Ekf::Mat P = [] {
    Ekf::Mat p = Ekf::Mat::Zero();
    p.topLeftCorner<2, 2>() << 1.0, 0.2, 0.2, 0.8;
    p(2, 2) = p(3, 3) = 0.04;
    p(4, 4) = p(5, 5) = 0.01;
    return p;
  }();
  const Eigen::LLT<Ekf::Mat> chol(P);
  const double sigma2 = 0.01;  // the range's noise variance
  const double alpha = 0.3;  // e_j = alpha e_pos, so cov(e_j) = alpha^2 P_pos = P_j exactly
  const Eigen::Matrix2d Pj = alpha * alpha * P.topLeftCorner<2, 2>();
  const Ekf::Vec truth = (Ekf::Vec() << 1.0, 2.0, 0.1, -0.1, 0.0, 0.0).finished();
  const double peer_x = 4.0, peer_y = -1.0;
  double nees_ci = 0, nees_cu = 0;
  const int draws = 20000;
  for (int k = 0; k < draws; ++k) {
    Ekf::Vec n;
    for (int i = 0; i < Ekf::kN; ++i) n(i) = n01(rng);
    const Ekf::Vec err = chol.matrixL() * n;
    const double ex = alpha * err(0), ey = alpha * err(1);  // the peer's estimate error
    const double z = std::hypot(truth(0) - peer_x, truth(1) - peer_y) + std::sqrt(sigma2) * n01(rng);
    const double hx = (truth(0) - peer_x), hy = (truth(1) - peer_y), hn = std::hypot(hx, hy);
    const double r = sigma2 + (Pj(0, 0) * hx * hx + 2 * Pj(0, 1) * hx * hy + Pj(1, 1) * hy * hy) / (hn * hn);  // CU
    Ekf ci, cu;
    ci.set(truth + err, P);
    cu.set(truth + err, P);
    ASSERT_TRUE(fuse_ci(ci, peer_x + ex, peer_y + ey, z, r, sigma2));
    ASSERT_EQ(mm_twr_update(cu, peer_x + ex, peer_y + ey, z, r, 0.0), UpdateOutcome::kApplied);
    const Ekf::Vec eci = ci.x() - truth, ecu = cu.x() - truth;
    nees_ci += eci.dot(ci.P().ldlt().solve(eci));
    nees_cu += ecu.dot(cu.P().ldlt().solve(ecu));
  }
  nees_ci /= draws;
  nees_cu /= draws;
  EXPECT_LE(nees_ci, 6.0 + 0.15) << "CU: " << nees_cu;
  EXPECT_GT(nees_cu, 6.0 + 0.15) << "the case does not discriminate: CU is not over-confident in it";
}

}  // namespace
}  // namespace uwbsim
