// EKF (SPEC 4): prediction, TDOA and TWR measurement models, Joseph-form updates.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "test_util.h"
#include "uwbsim/ekf.h"
#include "uwbsim/measurement.h"
#include "uwbsim/rng.h"

namespace uwbsim {
namespace {

void expect_spd(const Ekf::Mat& P) {
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  Eigen::SelfAdjointEigenSolver<Ekf::Mat> es(P);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}

TEST(Ekf, StaticTdoaConvergesToTheTruthAndStaysSymmetricPositiveDefinite) {
  Params p = test::params();
  const double tx = 3.0, ty = -1.0;
  Ekf ekf;
  ekf.init(tx + 0.8, ty - 0.6, 0, 0, 1.0, 0.1, 0.01);
  EkfNoise q = EkfNoise::from(p);
  Rng noise(5, 0, Purpose::kTdoaNoise);
  const auto& a = p.anchors;
  const int n = static_cast<int>(a.size());
  for (int k = 0; k < 20 * 250; ++k) {  // 20 s at 250 Hz, a TDOA every 5th step (50 Hz)
    ekf.predict(0.0, 0.0, 0.004, q);
    if (k % 5 == 0) {
      const int i = (k / 5) % n, j = (i + 1) % n;
      const double d = std::hypot(tx - a[j].x_m, ty - a[j].y_m) - std::hypot(tx - a[i].x_m, ty - a[i].y_m);
      mm_tdoa_update(ekf, a[i].x_m, a[i].y_m, a[j].x_m, a[j].y_m, d + noise.normal(0.22), 0.22, 0.0);
      expect_spd(ekf.P());
    }
  }
  // Converged: the error is small and within 3 sigma of what the filter claims.
  EXPECT_NEAR(ekf.px(), tx, 3 * std::sqrt(ekf.pxx()));
  EXPECT_NEAR(ekf.py(), ty, 3 * std::sqrt(ekf.pyy()));
  EXPECT_LT(std::hypot(ekf.px() - tx, ekf.py() - ty), 0.25) << "from an initial error of 1 m";
  EXPECT_LT(ekf.pxx() + ekf.pyy(), 0.05) << "pxx " << ekf.pxx() << " pyy " << ekf.pyy();
}

TEST(Ekf, PredictionIntegratesTheAccelerometerExactlyForAConstantInput) {
  Params p = test::params();
  Ekf ekf;
  ekf.init(0, 0, 1.0, 0, 0.1, 0.1, 0.01);
  EkfNoise q = EkfNoise::from(p);
  for (int k = 0; k < 250; ++k) ekf.predict(0.0, 0.5, 0.004, q);
  EXPECT_NEAR(ekf.px(), 1.0, 1e-12);
  EXPECT_NEAR(ekf.py(), 0.25, 1e-12);
  EXPECT_NEAR(ekf.vy(), 0.5, 1e-12);
  expect_spd(ekf.P());
  // The bias is unobserved while predicting: position variance grows like (t^2/2)^2 sigma_b^2.
  EXPECT_GT(ekf.pxx(), 0.1 * 0.1 + 0.1 * 0.1 + 0.25 * 0.25 * 1e-4 * 0.99);
}

TEST(Ekf, GatingRejectsAnOutlierAndLeavesTheStateUntouched) {
  Ekf ekf;
  ekf.init(0, 0, 0, 0, 0.1, 0.1, 0.01);
  const Ekf::Vec x0 = ekf.x();
  EXPECT_EQ(mm_twr_update(ekf, 5.0, 0.0, 10.0, 0.16 * 0.16, 5.0), UpdateOutcome::kRejected);
  EXPECT_EQ(ekf.x(), x0);
  EXPECT_EQ(mm_twr_update(ekf, 5.0, 0.0, 5.1, 0.16 * 0.16, 5.0), UpdateOutcome::kApplied);
  EXPECT_LT(ekf.px(), 0.0);  // range longer than predicted pushes away from the peer at +x
  expect_spd(ekf.P());
}

TEST(Ekf, TwrOnTopOfThePeerIsRejected) {
  Ekf ekf;
  ekf.init(1, 1, 0, 0, 0.1, 0.1, 0.01);
  EXPECT_EQ(mm_twr_update(ekf, 1.0, 1.0, 0.5, 0.1, 0.0), UpdateOutcome::kRejected);
}

TEST(Ekf, TdoaJacobianMatchesFiniteDifferences) {
  // The update moves the estimate along K = P H^T / S; check H numerically via a tiny innovation.
  const double ax = -12, ay = -1.5, bx = 12, by = 3, px = 1.3, py = 0.4;
  auto h = [&](double x, double y) { return std::hypot(x - bx, y - by) - std::hypot(x - ax, y - ay); };
  Ekf ekf;
  ekf.init(px, py, 0, 0, 1.0, 1.0, 1.0);
  const double eps = 1e-6;
  const double hx = (h(px + eps, py) - h(px - eps, py)) / (2 * eps);
  const double hy = (h(px, py + eps) - h(px, py - eps)) / (2 * eps);
  mm_tdoa_update(ekf, ax, ay, bx, by, h(px, py) + 1e-3, 1.0, 0.0);
  // With P = I on the position block and R = 1: dx = H^T * 1e-3 / (|H|^2 + 1).
  const double s = hx * hx + hy * hy + 1.0;
  EXPECT_NEAR(ekf.px() - px, hx * 1e-3 / s, 1e-9);
  EXPECT_NEAR(ekf.py() - py, hy * 1e-3 / s, 1e-9);
}


}  // namespace
}  // namespace uwbsim

namespace uwbsim {
namespace {

TEST(Ekf, FastPredictionEqualsTheDenseProduct) {
  const Params p = test::params({"ekf_bias_walk_mps2_sqrt_s=0.003"});
  const EkfNoise q = EkfNoise::from(p);
  Ekf ekf;
  ekf.init(1, 2, 0.3, -0.1, 0.2, 0.1, 0.02);
  // A full, correlated covariance first (a few updates), then one prediction against F P F^T + Q.
  mm_tdoa_update(ekf, -12, -1.5, 12, 3, 1.0, 0.22, 0);
  mm_twr_update(ekf, 4, 4, 3.0, 0.05, 0);
  const Ekf::Mat p0 = ekf.P();
  const double dt = 0.004, c = 0.5 * dt * dt;
  Ekf::Mat F = Ekf::Mat::Identity();
  for (int a = 0; a < 2; ++a) {
    F(a, 2 + a) = dt;
    F(a, 4 + a) = -c;
    F(2 + a, 4 + a) = -dt;
  }
  Ekf::Mat Q = Ekf::Mat::Zero();
  const double sa2 = q.accel_var_per_step_mps2_2;
  for (int a = 0; a < 2; ++a) {
    Q(a, a) = sa2 * c * c;
    Q(a, 2 + a) = Q(2 + a, a) = sa2 * c * dt;
    Q(2 + a, 2 + a) = sa2 * dt * dt;
    Q(4 + a, 4 + a) = q.bias_walk_var_per_s * dt;
  }
  ekf.predict(0.1, -0.2, dt, q);
  const Ekf::Mat want = F * p0 * F.transpose() + Q;
  EXPECT_LT((ekf.P() - want).cwiseAbs().maxCoeff(), 1e-15 * want.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace uwbsim

namespace uwbsim {
namespace {

// One scalar TDOA update's posterior cost J(p) = |p - p0|^2 / s2 + (z - h(p))^2 / r (position block, P0 = s2 I):
// its minimiser is the MAP the iterated update must reach.
struct TdoaMap {
  double ax, ay, bx, by, z, r, p0x, p0y, s2;
  double h(double x, double y) const { return std::hypot(x - bx, y - by) - std::hypot(x - ax, y - ay); }
  double cost(double x, double y) const {
    const double e = z - h(x, y);
    return ((x - p0x) * (x - p0x) + (y - p0y) * (y - p0y)) / s2 + e * e / r;
  }
  // |grad J| by central differences, relative to the size of its two terms at that point.
  double relative_gradient(double x, double y) const {
    const double eps = 1e-6;
    const double gx = (cost(x + eps, y) - cost(x - eps, y)) / (2 * eps);
    const double gy = (cost(x, y + eps) - cost(x, y - eps)) / (2 * eps);
    const double prior = 2 * std::hypot(x - p0x, y - p0y) / s2;
    return std::hypot(gx, gy) / prior;
  }
};

TEST(Ekf, IteratedTdoaUpdateWithOneIterationIsThePlainUpdateBitForBit) {
  Ekf a, b;
  a.init(1.3, 0.4, 0.2, -0.1, 3.0, 0.5, 0.05);
  b = a;
  mm_tdoa_update(a, -12, -1.5, 12, 3, 2.5, 0.27, 0.0);
  mm_tdoa_update(b, -12, -1.5, 12, 3, 2.5, 0.27, 0.0, 0.0, 0.0, 1);
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.P(), b.P());
}

TEST(Ekf, IteratedTdoaUpdateReachesTheMapWhereOneLinearStepOvershoots) {
  // After a blind stretch: the prior is 8 m wide and 6 m off; the anchors are near (strong curvature).
  TdoaMap m{-3, 0, 3, 0, 0, 0.27 * 0.27, 0, 0, 64.0};
  const double tx = 2.0, ty = 1.0;  // the truth: z = h(truth) exactly
  m.z = m.h(tx, ty);
  m.p0x = tx - 5.0;
  m.p0y = ty + 3.5;
  Ekf plain, iter;
  plain.init(m.p0x, m.p0y, 0, 0, 8.0, 0.1, 0.01);
  iter = plain;
  ASSERT_EQ(mm_tdoa_update(plain, m.ax, m.ay, m.bx, m.by, m.z, 0.27, 0.0), UpdateOutcome::kApplied);
  ASSERT_EQ(mm_tdoa_update(iter, m.ax, m.ay, m.bx, m.by, m.z, 0.27, 0.0, 0.0, 0.0, 50), UpdateOutcome::kApplied);
  // The Gauss-Newton fixed point is where grad J = 0 (prior pull and measurement pull cancel): check it. (Here
  // the iterates spiral in at ~0.7 per step, so 50; the preset's 5 take the first metres of the overshoot.)
  EXPECT_LT(m.relative_gradient(iter.px(), iter.py()), 1e-5) << "iterated (" << iter.px() << ", " << iter.py() << ")";
  // The case is one where linearising once is far off, or the test proves nothing.
  EXPECT_GT(m.relative_gradient(plain.px(), plain.py()), 0.5);
  EXPECT_GT(std::hypot(plain.px() - iter.px(), plain.py() - iter.py()), 0.5);
  EXPECT_LT(m.cost(iter.px(), iter.py()), m.cost(plain.px(), plain.py()));
  EXPECT_LT(std::hypot(iter.px() - tx, iter.py() - ty), std::hypot(plain.px() - tx, plain.py() - ty));
  expect_spd(iter.P());
}

TEST(Ekf, IteratedTdoaUpdateGatesOnTheFirstInnovation) {
  Ekf ekf;
  ekf.init(0, 0, 0, 0, 0.1, 0.1, 0.01);
  const Ekf::Vec x0 = ekf.x();
  EXPECT_EQ(mm_tdoa_update(ekf, -3, 0, 3, 0, 5.0, 0.2, 3.0, 0.0, 0.0, 5), UpdateOutcome::kRejected);
  EXPECT_EQ(ekf.x(), x0);
}


// --- Schmidt consider states of the persistent TDOA errors (issue 20, docs/errors.md) ---

constexpr int kNa = 8;
ConsiderModel consider8() {
  ConsiderModel m;
  m.anchors = kNa;
  m.field_var_m2 = 0.15 * 0.15;
  m.field_corr_m = 0.58;
  m.offset_var_m2 = 0.07 * 0.07;
  return m;
}

TEST(EkfConsider, OffIsThePlainFilterBitForBit) {
  Params p = test::params();
  const EkfNoise q = EkfNoise::from(p);
  Ekf a, b;
  a.init(1.3, 0.4, 0.2, -0.1, 0.5, 0.1, 0.05);
  b = a;
  b.set_consider(ConsiderModel{});  // anchors = 0: off
  for (int k = 0; k < 50; ++k) {
    a.predict(0.1, -0.2, 0.004, q);
    b.predict(0.1, -0.2, 0.004, q);
    mm_tdoa_update(a, -12, -1.5, 12, 3, 2.5, 0.27, 0.0, 0.0, 0.0, 5);
    mm_tdoa_update(b, -12, -1.5, 12, 3, 2.5, 0.27, 0.0, 0.0, 0.0, 5, 0, 5);  // indices given, no consider state
    mm_twr_update(a, 2, 2, 1.9, 0.09, 0.0);
    mm_twr_update(b, 2, 2, 1.9, 0.09, 0.0);
  }
  EXPECT_FALSE(b.considers());
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.P(), b.P());
}

// The Schmidt update against the augmented Kalman filter written out densely: state (x, f, o), covariance
// [[P, C], [C^T, B]], B = diag(field, offset); x, P and C must agree (the augmented filter also updates B and
// the consider estimates, which the Schmidt filter leaves alone by construction).
TEST(EkfConsider, UpdateAndPredictEqualTheAugmentedFilter) {
  using Big = Eigen::Matrix<double, 6 + 2 * kNa, 6 + 2 * kNa>;
  using BigV = Eigen::Matrix<double, 6 + 2 * kNa, 1>;
  const ConsiderModel cm = consider8();
  Params p = test::params();
  const EkfNoise q = EkfNoise::from(p);
  Ekf e;
  e.init(1.0, -0.5, 0.6, 0.2, 0.4, 0.2, 0.05);
  e.set_consider(cm);
  Big A = Big::Zero();
  A.topLeftCorner<6, 6>() = e.P();
  for (int j = 0; j < kNa; ++j) {
    A(6 + j, 6 + j) = cm.field_var_m2;
    A(6 + kNa + j, 6 + kNa + j) = cm.offset_var_m2;
  }
  BigV xa = BigV::Zero();
  xa.head<6>() = e.x();
  const double dt = 0.004;
  for (int k = 0; k < 40; ++k) {
    // predict: F on the state block, the fields decay by rho = exp(-|v| dt / L) at the predicted speed
    e.predict(0.3, -0.1, dt, q);
    const double rho = std::exp(-std::hypot(e.vx(), e.vy()) * dt / cm.field_corr_m);
    xa.head<6>() = e.x();
    Big F = Big::Identity();
    const double c = 0.5 * dt * dt;
    for (int ax = 0; ax < 2; ++ax) {
      F(ax, 2 + ax) = dt;
      F(ax, 4 + ax) = -c;
      F(2 + ax, 4 + ax) = -dt;
    }
    for (int j = 0; j < kNa; ++j) F(6 + j, 6 + j) = rho;
    Big Q = Big::Zero();
    Q.topLeftCorner<6, 6>() = e.P() - (F.topLeftCorner<6, 6>() * A.topLeftCorner<6, 6>() * F.topLeftCorner<6, 6>().transpose());
    for (int j = 0; j < kNa; ++j) Q(6 + j, 6 + j) = (1 - rho * rho) * cm.field_var_m2;
    A = F * A * F.transpose() + Q;
    // a TDOA pair (i, j) (a linear row here: the algebra, not the linearisation, is under test)
    const int i = k % kNa, j = (3 * k + 1) % kNa;
    if (i == j) continue;
    Ekf::Row H = Ekf::Row::Zero();
    H(0) = 0.6;
    H(1) = -0.3;
    const double r = 0.12 * 0.12, nu = 0.05 * ((k % 5) - 2);
    ASSERT_EQ(e.update_consider(nu, H, r, i, j, 0.0), UpdateOutcome::kApplied);
    Eigen::Matrix<double, 1, 6 + 2 * kNa> Ha = Eigen::Matrix<double, 1, 6 + 2 * kNa>::Zero();
    Ha.head<6>() = H;
    Ha(6 + j) += 1;
    Ha(6 + i) -= 1;
    Ha(6 + kNa + j) += 1;
    Ha(6 + kNa + i) -= 1;
    const double s = (Ha * A * Ha.transpose())(0, 0) + r;
    const BigV K = A * Ha.transpose() / s;
    xa += K * nu;
    A = A - K * s * K.transpose();
    // a position-only update (a range) carries no consider state
    if (k % 3 == 0) {
      Ekf::Row G = Ekf::Row::Zero();
      G(0) = 0.8;
      G(1) = 0.6;
      ASSERT_EQ(e.update(0.02, G, 0.09, 0.0), UpdateOutcome::kApplied);
      Eigen::Matrix<double, 1, 6 + 2 * kNa> Ga = Eigen::Matrix<double, 1, 6 + 2 * kNa>::Zero();
      Ga.head<6>() = G;
      const double sg = (Ga * A * Ga.transpose())(0, 0) + 0.09;
      const BigV Kg = A * Ga.transpose() / sg;
      xa += Kg * 0.02;
      A = A - Kg * sg * Kg.transpose();
    }
    // Schmidt: the consider block keeps its prior (the augmented filter's shrinks); restore it there.
    A.bottomRightCorner<2 * kNa, 2 * kNa>().setZero();
    for (int jj = 0; jj < kNa; ++jj) {
      A(6 + jj, 6 + jj) = cm.field_var_m2;
      A(6 + kNa + jj, 6 + kNa + jj) = cm.offset_var_m2;
    }
    xa.tail<2 * kNa>().setZero();
    EXPECT_LT((e.x() - xa.head<6>()).cwiseAbs().maxCoeff(), 1e-12) << "k " << k;
    EXPECT_LT((e.P() - A.topLeftCorner<6, 6>()).cwiseAbs().maxCoeff(), 1e-12) << "k " << k;
    EXPECT_LT((e.consider_cov() - A.topRightCorner<6, 2 * kNa>()).cwiseAbs().maxCoeff(), 1e-12) << "k " << k;
    expect_spd(e.P());
  }
}

// A static tag among 8 anchors whose TDOA carries constant per-anchor offsets: told as white noise the filter's
// P falls as 1/N while the error stays at the offsets' level (NEES far above 2); told as consider states its
// NEES is the chi-square's 2.
TEST(EkfConsider, ConstantOffsetsToldAsConsiderStatesKeepTheNeesHonest) {
  Params p = test::params();
  p.ekf_accel_model_mps2 = 0.0;
  const EkfNoise q = EkfNoise::from(p);
  const auto& a = p.anchors;
  ASSERT_EQ(static_cast<int>(a.size()), kNa);
  const double so = 0.1, sw = 0.05, tx = 2.0, ty = 1.0;
  ConsiderModel cm;
  cm.anchors = kNa;
  cm.offset_var_m2 = so * so;
  Rng rng(11, 0, Purpose::kTdoaNoise);
  double nees_plain = 0, nees_consider = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    double o[kNa];
    for (double& v : o) v = rng.normal(so);
    const double x0 = tx + rng.normal(0.3), y0 = ty + rng.normal(0.3);
    Ekf plain, cons;
    plain.init(x0, y0, 0, 0, 0.3, 0.01, 0.001);
    cons = plain;
    cons.set_consider(cm);
    for (int k = 0; k < 300; ++k) {
      plain.predict(0, 0, 0.02, q);
      cons.predict(0, 0, 0.02, q);
      const int i = static_cast<int>(rng.uniform() * kNa), j = (i + 1 + static_cast<int>(rng.uniform() * (kNa - 1))) % kNa;
      const double d = std::hypot(tx - a[j].x_m, ty - a[j].y_m) - std::hypot(tx - a[i].x_m, ty - a[i].y_m) + o[j] - o[i] +
                       rng.normal(sw);
      mm_tdoa_update(plain, a[i].x_m, a[i].y_m, a[j].x_m, a[j].y_m, d, std::sqrt(sw * sw + 2 * so * so), 0.0);
      mm_tdoa_update(cons, a[i].x_m, a[i].y_m, a[j].x_m, a[j].y_m, d, sw, 0.0, 0.0, 0.0, 1, i, j);
    }
    auto nees = [&](const Ekf& e) {
      Eigen::Vector2d err(e.px() - tx, e.py() - ty);
      return (err.transpose() * e.P().topLeftCorner<2, 2>().inverse() * err)(0, 0);
    };
    nees_plain += nees(plain) / trials;
    nees_consider += nees(cons) / trials;
  }
  EXPECT_GT(nees_plain, 5.0) << "the white-noise filter must be over-confident here, or the test proves nothing";
  EXPECT_GT(nees_consider, 1.5);
  EXPECT_LT(nees_consider, 2.6);
}

// --- The TDOA recovery rule (ekf_tdoa_recover_sigma; issue 20, docs/errors.md "The n = 2 lock-out") ---

// The widening puts the innovation exactly on recover_sigma; within it nothing changes (the plain update's bits).
TEST(EkfTdoaRecover, WideningPutsTheInnovationOnTheBoundAndLeavesBelievableOnesAlone) {
  Ekf e;
  e.init(2.0, 2.5, 0.1, 0.0, 0.07, 0.05, 0.07);
  e.set_consider(consider8());
  const double ai_x = -12, ai_y = -3, aj_x = -12, aj_y = 3;
  const auto m = mm_tdoa(e.x(), ai_x, ai_y, aj_x, aj_y, 0.0, 0.12);
  ASSERT_TRUE(m);
  Ekf::Vec u;
  double q;
  e.consider_terms(2, 6, u, q);
  auto s_of = [&](const Ekf& f) { return (m->H * f.P() * m->H.transpose())(0, 0) + 2.0 * (m->H * u)(0, 0) + q + m->r; };
  const double h0 = std::hypot(2.0 - aj_x, 2.5 - aj_y) - std::hypot(2.0 - ai_x, 2.5 - ai_y);
  const double nu = 20.0 * std::sqrt(s_of(e)), d_far = h0 + nu;  // a TDOA 20 sigma off
  const double beta = tdoa_widen_to(nu, s_of(e), m->H, 5.0);
  ASSERT_GT(beta, 0.0);
  Ekf w = e;
  w.widen_position(beta);
  EXPECT_NEAR(nu * nu / s_of(w), 25.0, 1e-9);
  EXPECT_EQ(tdoa_widen_to(nu, s_of(e), m->H, 0.0), 0.0);  // off
  EXPECT_EQ(tdoa_widen_to(4.0 * std::sqrt(s_of(e)), s_of(e), m->H, 5.0), 0.0);  // within: none
  // The update itself: a run of far TDOAs widens, a believable one is the plain update bit for bit.
  // after = 1: the first far TDOA is rejected (a gross error, untouched state), the second widens and updates
  Ekf a = e, b = e;
  TdoaRecovery rec;
  rec.sigma = 5.0;
  rec.after = 1;
  ASSERT_EQ(mm_tdoa_update(a, ai_x, ai_y, aj_x, aj_y, d_far, 0.12, 0.0, 0.0, 0.0, 5, 2, 6, &rec), UpdateOutcome::kRejected);
  EXPECT_EQ(a.x(), e.x());
  EXPECT_EQ(a.P(), e.P());
  EXPECT_EQ(rec.run, 1);
  ASSERT_EQ(mm_tdoa_update(a, ai_x, ai_y, aj_x, aj_y, d_far, 0.12, 0.0, 0.0, 0.0, 5, 2, 6, &rec), UpdateOutcome::kApplied);
  EXPECT_EQ(rec.rejected, 1);
  EXPECT_EQ(rec.widened, 1);
  EXPECT_EQ(rec.run, 0);
  EXPECT_GT(a.pxx(), e.pxx() + 0.5 * beta);  // widened: x, which this pair (both anchors at x = -12) hardly sees, stays wide
  Ekf plain = e;
  mm_tdoa_update(plain, ai_x, ai_y, aj_x, aj_y, d_far, 0.12, 0.0, 0.0, 0.0, 5, 2, 6);
  EXPECT_GT(std::fabs(a.py() - e.py()), 3.0 * std::fabs(plain.py() - e.py()));  // not the tight prior's P-sized step
  const double d_near = h0 + 2.0 * std::sqrt(s_of(e));
  a = e;
  rec.run = 1;
  ASSERT_EQ(mm_tdoa_update(a, ai_x, ai_y, aj_x, aj_y, d_near, 0.12, 0.0, 0.0, 0.0, 5, 2, 6, &rec), UpdateOutcome::kApplied);
  EXPECT_EQ(rec.widened, 1);
  EXPECT_EQ(rec.run, 0);  // an accepted TDOA shortens the run by one
  ASSERT_EQ(mm_tdoa_update(b, ai_x, ai_y, aj_x, aj_y, d_near, 0.12, 0.0, 0.0, 0.0, 5, 2, 6), UpdateOutcome::kApplied);
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.P(), b.P());
  EXPECT_EQ(a.consider_cov(), b.consider_cov());
  // the gate (wider than the bound) still rejects first
  a = e;
  rec = TdoaRecovery{};
  rec.sigma = 5.0;
  EXPECT_EQ(mm_tdoa_update(a, ai_x, ai_y, aj_x, aj_y, d_far, 0.12, 10.0, 0.0, 0.0, 5, 2, 6, &rec), UpdateOutcome::kRejected);
  EXPECT_EQ(rec.widened, 0);
  EXPECT_EQ(a.P(), e.P());
}

// The lock-out in small: a static tag at (2, -3) under the default anchors (two lines x = +-12), its filter
// 6 m off at the mirror y = +3 with the centimetre-wide P that peer ranging leaves after a blind stretch, the
// preset's told values (consider states, iterated update). Without the rule the TDOAs, tens of sigmas off, move
// it by P-sized steps: still > 4 m off after 1 s; with the widening, back within 1 m.
TEST(EkfTdoaRecover, AnOverConfidentFilterFarOffComesBackWithTheRuleAndNotWithout) {
  Params p = test::params();
  const auto& a = p.anchors;
  ASSERT_EQ(static_cast<int>(a.size()), kNa);
  EkfNoise q;
  q.accel_var_per_step_mps2_2 = 0.011 * 0.011 / 4 + 0.58 * 0.58;
  q.bias_walk_var_per_s = 0.0033 * 0.0033;
  const double tx = 2.0, ty = -3.0;
  auto fly = [&](double recover_sigma, int64_t& recovered) {
    Ekf e;
    e.init(tx + 0.3, -ty, 0, 0, std::sqrt(0.005), 0.05, 0.0687);
    e.set_consider(consider8());
    Rng rng(3, 0, Purpose::kTdoaNoise);
    TdoaRecovery rec;
    rec.sigma = recover_sigma;
    rec.after = 0;  // widen at the first (the run before it: the test above)
    for (int k = 0; k < 250; ++k) {  // 1 s at 250 Hz, a TDOA pair every 5th step (50 Hz)
      e.predict(0.0, 0.0, 0.004, q);
      if (k % 5) continue;
      const int i = static_cast<int>(rng.uniform() * kNa), j = (i + 1 + static_cast<int>(rng.uniform() * (kNa - 1))) % kNa;
      const double d = std::hypot(tx - a[j].x_m, ty - a[j].y_m) - std::hypot(tx - a[i].x_m, ty - a[i].y_m) + rng.normal(0.12);
      mm_tdoa_update(e, a[i].x_m, a[i].y_m, a[j].x_m, a[j].y_m, d, 0.12, 0.0, 0.0, 0.0, 5, i, j, &rec);
      expect_spd(e.P());
    }
    recovered = rec.widened;
    return std::hypot(e.px() - tx, e.py() - ty);
  };
  int64_t n_off = 0, n_on = 0;
  const double err_off = fly(0.0, n_off), err_on = fly(5.0, n_on);
  EXPECT_EQ(n_off, 0);
  EXPECT_GT(err_off, 4.0) << "without the rule the filter must stay locked out here, or the test proves nothing";
  EXPECT_GE(n_on, 1);
  EXPECT_LT(err_on, 1.0);
}

}  // namespace
}  // namespace uwbsim
