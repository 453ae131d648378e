// Scheme step: range + Final message -> distanceMeasurement_t with stdDev = sqrt(R).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

extern "C" {
#include "uwb_range_step.h"
}

namespace {

uwb_peer_msg_t Peer(uint8_t flags = UWB_PEER_MSG_FLAG_POS_VALID | UWB_PEER_MSG_FLAG_COV_VALID) {
  uwb_peer_msg_t m{};
  m.sender_id = 4;
  m.x_m = 1.0f;
  m.y_m = 0.0f;
  m.pxx_m2 = 0.09f;
  m.pxy_m2 = 0.02f;
  m.pyy_m2 = 0.04f;
  m.flags = flags;
  return m;
}

const uwb_pos_estimate_t kSelf{5.0f, 0.0f, 0.01f, 0.0f, 0.01f};

TEST(UwbRangeStep, EachSchemeFeedsDistanceAndSqrtR) {
  const auto peer = Peer();
  const float sigma = 0.16f;
  struct Case {
    uwb_scheme_t s;
    float r;
  } cases[] = {{UWB_SCHEME_SIMPLE, sigma * sigma}, {UWB_SCHEME_CU, sigma * sigma + 0.09f}};
  for (const auto &c : cases) {
    distanceMeasurement_t d{};
    uwb_range_meas_t meas{};
    ASSERT_EQ(uwb_range_step(c.s, 4.2f, sigma, &kSelf, 0.7f, &peer, &d, &meas, nullptr), UWB_STEP_FUSED);
    EXPECT_FLOAT_EQ(d.x, 1.0f);
    EXPECT_FLOAT_EQ(d.y, 0.0f);
    EXPECT_FLOAT_EQ(d.z, 0.7f);  // peer assumed at our height
    EXPECT_EQ(d.anchorId, 4);
    EXPECT_FLOAT_EQ(d.distance, 4.2f);
    EXPECT_NEAR(d.stdDev, std::sqrt(c.r), 1e-6);
  }
  distanceMeasurement_t d{};
  uwb_range_meas_t meas{};
  ASSERT_EQ(uwb_range_step(UWB_SCHEME_CICU, 4.2f, sigma, &kSelf, 0.7f, &peer, &d, &meas, nullptr), UWB_STEP_FUSED);
  EXPECT_FLOAT_EQ(d.distance, static_cast<float>(meas.z_m));  // d_CI
  EXPECT_GT(d.distance, 4.0f);
  EXPECT_LT(d.distance, 4.2f);
  EXPECT_NEAR(d.stdDev, std::sqrt(static_cast<float>(meas.r_m2)), 1e-6);
}

// Scheme ci (uwb_range_step_ci): CU's distance with the split intersection's noise and the covariance
// scale 1 / omega, omega the minimiser of det P+ over the drone's nine states, s = u^T P_pos u.
double CiLogDet(double n, double s, double vf, double vp, double w) {
  const double r = vf + vp / (1.0 - w);
  return -(n - 1.0) * std::log(w) + std::log(r) - std::log(s + w * r);
}

TEST(UwbRangeStep, CiFusesWithTheIntersectionsNoiseAndScale) {
  auto peer = Peer();                                       // at (1, 0): u = (1, 0), S(P_j) = 0.09
  const uwb_pos_estimate_t self{5.0f, 0.0f, 1.5f, 0.1f, 0.3f};  // s = 1.5
  const float sigma = 0.16f;
  distanceMeasurement_t d{};
  uwb_range_meas_t meas{};
  float scale = 0;
  ASSERT_EQ(uwb_range_step_ci(4.2f, sigma, &self, 0.7f, &peer, &d, &meas, &scale), UWB_STEP_FUSED);
  EXPECT_FLOAT_EQ(d.x, 1.0f);
  EXPECT_FLOAT_EQ(d.y, 0.0f);
  EXPECT_FLOAT_EQ(d.z, 0.7f);
  EXPECT_EQ(d.anchorId, 4);
  EXPECT_FLOAT_EQ(d.distance, 4.2f);  // CU's range
  const double w = 1.0 / scale, vf = 0.16 * 0.16, vp = 0.09;
  ASSERT_GT(w, 0.5);
  ASSERT_LT(w, 1.0);
  EXPECT_NEAR(d.stdDev * d.stdDev, w * (vf + vp / (1.0 - w)), 1e-4);
  EXPECT_NEAR(meas.r_m2, w * (vf + vp / (1.0 - w)), 1e-4);
  // omega minimises det P+ over the nine states: both neighbours are worse, and it shrinks det P
  const double f = CiLogDet(UWB_CI_N_STATES, 1.5, vf, vp, w);
  EXPECT_LT(f, 0.0);
  EXPECT_LT(f, CiLogDet(UWB_CI_N_STATES, 1.5, vf, vp, w - 0.01));
  EXPECT_LT(f, CiLogDet(UWB_CI_N_STATES, 1.5, vf, vp, w + 0.005));
  EXPECT_NEAR(w, 0.948, 0.002);  // n = 9; the simulator's six states would give a smaller omega
  // at s = 0.6 the own filter is sure enough: no omega shrinks det P over nine states
  const uwb_pos_estimate_t sure{5.0f, 0.0f, 0.6f, 0.1f, 0.3f};
  EXPECT_EQ(uwb_range_step_ci(4.2f, sigma, &sure, 0.7f, &peer, &d, &meas, &scale), UWB_STEP_CI_NO_OMEGA);
  // a peer far less sure than we are (S(P_j) = 5 m^2): no omega shrinks det P
  peer.pxx_m2 = 5.0f;
  EXPECT_EQ(uwb_range_step_ci(4.2f, sigma, &self, 0.7f, &peer, &d, &meas, &scale), UWB_STEP_CI_NO_OMEGA);
  // a known peer (S(P_j) = 0): the Kalman update, no inflation
  peer.pxx_m2 = peer.pxy_m2 = peer.pyy_m2 = 0.0f;
  ASSERT_EQ(uwb_range_step_ci(4.2f, sigma, &self, 0.7f, &peer, &d, &meas, &scale), UWB_STEP_FUSED);
  EXPECT_FLOAT_EQ(scale, 1.0f);
  EXPECT_NEAR(d.stdDev, sigma, 1e-6);
}

TEST(UwbRangeStep, CiRefusesWhatCuRefusesAndNeverFusesNonFinite) {
  auto peer = Peer();
  const uwb_pos_estimate_t self{5.0f, 0.0f, 0.6f, 0.1f, 0.3f};
  distanceMeasurement_t d{};
  uwb_range_meas_t meas{};
  float scale = 0;
  EXPECT_EQ(uwb_range_step_ci(4, 0.16f, nullptr, 0, &peer, &d, &meas, &scale), UWB_STEP_NO_OWN_EST);
  auto no_cov = Peer(UWB_PEER_MSG_FLAG_POS_VALID);
  EXPECT_EQ(uwb_range_step_ci(4, 0.16f, &self, 0, &no_cov, &d, &meas, &scale), UWB_STEP_NO_PEER_COV);
  const uwb_pos_estimate_t coincident{1.0f, 0.0f, 0.6f, 0.0f, 0.6f};
  EXPECT_EQ(uwb_range_step_ci(4, 0.16f, &coincident, 0, &peer, &d, &meas, &scale), UWB_STEP_SCHEME_SKIP);
  const uwb_pos_estimate_t nan_cov{5.0f, 0.0f, NAN, 0.0f, 0.6f};  // s not finite: no omega
  EXPECT_EQ(uwb_range_step_ci(4, 0.16f, &nan_cov, 0, &peer, &d, &meas, &scale), UWB_STEP_CI_NO_OMEGA);
  EXPECT_EQ(scale, 0.0f) << "untouched when not fused";
}

TEST(UwbRangeStep, NotFusedCases) {
  distanceMeasurement_t d{};
  uwb_scheme_status_t st{};
  auto peer = Peer();
  EXPECT_EQ(uwb_range_step(UWB_SCHEME_OFF, 4, 0.16f, &kSelf, 0, &peer, &d, nullptr, nullptr), UWB_STEP_SCHEME_OFF);
  EXPECT_EQ(uwb_range_step(UWB_SCHEME_CU, 4, 0.16f, nullptr, 0, &peer, &d, nullptr, nullptr), UWB_STEP_NO_OWN_EST);
  auto no_cov = Peer(UWB_PEER_MSG_FLAG_POS_VALID);
  EXPECT_EQ(uwb_range_step(UWB_SCHEME_CU, 4, 0.16f, &kSelf, 0, &no_cov, &d, nullptr, nullptr), UWB_STEP_NO_PEER_COV);
  EXPECT_EQ(uwb_range_step(UWB_SCHEME_SIMPLE, 4, 0.16f, &kSelf, 0, &no_cov, &d, nullptr, nullptr), UWB_STEP_FUSED);
  auto no_pos = Peer(0);
  EXPECT_EQ(uwb_range_step(UWB_SCHEME_SIMPLE, 4, 0.16f, &kSelf, 0, &no_pos, &d, nullptr, nullptr),
            UWB_STEP_NO_PEER_POS);
  peer.x_m = 5.0f;  // coincident with us
  EXPECT_EQ(uwb_range_step(UWB_SCHEME_CICU, 0.1f, 0.16f, &kSelf, 0, &peer, &d, nullptr, &st), UWB_STEP_SCHEME_SKIP);
  EXPECT_EQ(st, UWB_SCHEME_SKIP_COINCIDENT);
}

// Issue 14 item 8: sigma = 2e37 passes the parameter check but R = sigma^2
// overflows the float handed to the estimator (stdDev = inf). Never fused.
TEST(UwbRangeStep, NonFiniteMeasurementIsNeverFused) {
  const auto peer = Peer();
  for (uwb_scheme_t scheme : {UWB_SCHEME_SIMPLE, UWB_SCHEME_CU, UWB_SCHEME_CICU}) {
    distanceMeasurement_t d{};
    d.stdDev = -1.0f;
    const uwb_step_result_t r = uwb_range_step(scheme, 4.2f, 2e37f, &kSelf, 0.7f, &peer, &d, nullptr, nullptr);
    EXPECT_NE(r, UWB_STEP_FUSED) << "scheme " << scheme << " gave stdDev " << d.stdDev;
    EXPECT_TRUE(r == UWB_STEP_NOT_FINITE || r == UWB_STEP_SCHEME_SKIP) << r;
    EXPECT_EQ(d.stdDev, -1.0f) << "output left untouched";
  }
  distanceMeasurement_t d{};
  EXPECT_NE(uwb_range_step(UWB_SCHEME_SIMPLE, INFINITY, 0.16f, &kSelf, 0.7f, &peer, &d, nullptr, nullptr),
            UWB_STEP_FUSED)
      << "an infinite range is not fused either";
}

// Pairwise hand-off (uwb_range_step_pairwise): upstream's distance update
// (h = (p - a)/|p - a| at its state, innovation d - |p - a|, R = stdDev^2),
// emulated here in double, must give the joint filter's own-position update
// x + c nu / S, P - c c^T / S with c = P_pos h_pos, S = h^T P h + r.
TEST(UwbRangeStep, PairwiseHandOffGivesTheJointOwnPositionUpdate) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 200; trial++) {
    const double a = 0.01 + 0.5 * std::fabs(U(rng)), c = 0.01 + 0.5 * std::fabs(U(rng));
    const double b = 0.9 * std::sqrt(a * c) * U(rng);
    const uwb_pos_estimate_t self{static_cast<float>(3 * U(rng)), static_cast<float>(3 * U(rng)),
                                  static_cast<float>(a), static_cast<float>(b), static_cast<float>(c)};
    uwb_pw_scalar_t u{};
    u.h[0] = static_cast<uwb_real>(2 * U(rng));
    u.h[1] = static_cast<uwb_real>(2 * U(rng));
    u.r = static_cast<uwb_real>(0.001 + 0.05 * std::fabs(U(rng)));
    u.innovation = static_cast<uwb_real>(0.5 * U(rng));
    distanceMeasurement_t d{};
    uwb_range_meas_t meas{};
    ASSERT_EQ(uwb_range_step_pairwise(&u, &self, 0.7f, 3, &d, &meas), UWB_STEP_FUSED) << trial;
    EXPECT_EQ(d.anchorId, 3);
    EXPECT_FLOAT_EQ(d.z, 0.7f);
    EXPECT_FLOAT_EQ(static_cast<float>(meas.r_m2), d.stdDev * d.stdDev);
    // the joint filter's own update, in double from the float inputs
    const double P[2][2] = {{self.pxx_m2, self.pxy_m2}, {self.pxy_m2, self.pyy_m2}};
    const double hx = u.h[0], hy = u.h[1];
    const double cx = P[0][0] * hx + P[0][1] * hy, cy = P[1][0] * hx + P[1][1] * hy;
    const double S = hx * cx + hy * cy + static_cast<double>(u.r), nu = u.innovation;
    // upstream's update at the estimate (z = anchor z: no z part)
    const double dx = self.x_m - static_cast<double>(d.x), dy = self.y_m - static_cast<double>(d.y);
    const double pred = std::hypot(dx, dy), ex = dx / pred, ey = dy / pred;
    const double R = static_cast<double>(d.stdDev) * d.stdDev;
    const double pex = P[0][0] * ex + P[0][1] * ey, pey = P[1][0] * ex + P[1][1] * ey;
    const double su = ex * pex + ey * pey + R, innov = static_cast<double>(d.distance) - pred;
    const double tol_x = 1e-4 * (1.0 + std::fabs(cx * nu / S));
    EXPECT_NEAR(pex / su * innov, cx * nu / S, tol_x) << trial;
    EXPECT_NEAR(pey / su * innov, cy * nu / S, 1e-4 * (1.0 + std::fabs(cy * nu / S))) << trial;
    const double scale = a + c;
    EXPECT_NEAR(P[0][0] - pex * pex / su, P[0][0] - cx * cx / S, 1e-4 * scale) << trial;
    EXPECT_NEAR(P[0][1] - pex * pey / su, P[0][1] - cx * cy / S, 1e-4 * scale) << trial;
    EXPECT_NEAR(P[1][1] - pey * pey / su, P[1][1] - cy * cy / S, 1e-4 * scale) << trial;
    EXPECT_GT(d.distance, 0.0f) << "the lever keeps the distance positive";
  }
}

TEST(UwbRangeStep, PairwiseHandOffRefusesWhatItCannotExpress) {
  distanceMeasurement_t d{};
  uwb_pw_scalar_t u{};
  u.h[0] = 1;
  u.r = 0.02f;
  u.h[2] = static_cast<uwb_real>(1e-3);  // a velocity entry: not a distance
  EXPECT_EQ(uwb_range_step_pairwise(&u, &kSelf, 0.5f, 1, &d, nullptr), UWB_STEP_SCHEME_SKIP);
  u.h[2] = 0;
  EXPECT_EQ(uwb_range_step_pairwise(&u, nullptr, 0.5f, 1, &d, nullptr), UWB_STEP_NO_OWN_EST);
  uwb_pw_scalar_t zero{};
  zero.r = 0.02f;
  EXPECT_EQ(uwb_range_step_pairwise(&zero, &kSelf, 0.5f, 1, &d, nullptr), UWB_STEP_SCHEME_OFF) << "no correction";
  u.innovation = static_cast<uwb_real>(NAN);
  EXPECT_EQ(uwb_range_step_pairwise(&u, &kSelf, 0.5f, 1, &d, nullptr), UWB_STEP_NOT_FINITE);
  u.innovation = 0;
  u.h[0] = static_cast<uwb_real>(0.1);
  u.r = static_cast<uwb_real>(1e38);  // stdDev^2 = r / m^2 overflows the float
  EXPECT_EQ(uwb_range_step_pairwise(&u, &kSelf, 0.5f, 1, &d, nullptr), UWB_STEP_NOT_FINITE);
}

}  // namespace
