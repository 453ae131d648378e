// Scheme math (SPEC §5) against hand-computed cases, degenerate inputs and a
// Monte-Carlo check of the CU noise model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

extern "C" {
#include "uwb_scheme.h"
}

namespace {

constexpr double kSigma = 0.16;  // SPEC §2 TWR sigma
constexpr double kVarTwr = kSigma * kSigma;

uwb_pos_estimate_t Est(double x, double y, double pxx = 0, double pxy = 0, double pyy = 0) {
  return uwb_pos_estimate_t{x, y, pxx, pxy, pyy};
}

TEST(UwbScheme, DirectionalVarianceAlongAxes) {
  EXPECT_DOUBLE_EQ(uwb_directional_variance(0.5, 0.2, 0.1, 1, 0), 0.5);
  EXPECT_DOUBLE_EQ(uwb_directional_variance(0.5, 0.2, 0.1, 0, 1), 0.1);
  EXPECT_DOUBLE_EQ(uwb_directional_variance(0.5, 0.2, 0.1, -1, 0), 0.5);
}

TEST(UwbScheme, DirectionalVarianceAt45DegreesUsesCrossTerm) {
  const double c = std::sqrt(0.5);
  // (Sxx + 2 Sxy + Syy) / 2 = (0.5 + 0.4 + 0.1) / 2
  EXPECT_NEAR(uwb_directional_variance(0.5, 0.2, 0.1, c, c), 0.5, 1e-15);
  // at -45 deg the cross-term flips sign: (0.5 - 0.4 + 0.1) / 2
  EXPECT_NEAR(uwb_directional_variance(0.5, 0.2, 0.1, c, -c), 0.1, 1e-15);
}

TEST(UwbScheme, SimpleUsesTwrVarianceOnly) {
  const auto self = Est(3, 0, 9, 9, 9);
  const auto peer = Est(0, 0, 4, 1, 2);
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_SIMPLE, 3.2, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_DOUBLE_EQ(m.z_m, 3.2);
  EXPECT_DOUBLE_EQ(m.r_m2, kVarTwr);
}

TEST(UwbScheme, SimpleIgnoresNonFiniteCovariance) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto self = Est(3, 0, nan, nan, nan);
  const auto peer = Est(0, 0, nan, nan, nan);
  uwb_range_meas_t m{};
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_SIMPLE, 3.0, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
}

TEST(UwbScheme, CuAlongXAxis) {
  const auto self = Est(5, 0);
  const auto peer = Est(1, 0, 0.09, 0.05, 0.25);  // u = (1, 0): S = pxx
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 4.1, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_DOUBLE_EQ(m.z_m, 4.1);
  EXPECT_NEAR(m.r_m2, kVarTwr + 0.09, 1e-15);
}

TEST(UwbScheme, CuAlongYAxisFromBelow) {
  const auto self = Est(1, -2);
  const auto peer = Est(1, 2, 0.09, 0.05, 0.25);  // u = (0, -1): S = pyy
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 4.0, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_NEAR(m.r_m2, kVarTwr + 0.25, 1e-15);
}

TEST(UwbScheme, CuAt45DegreesWithCrossTerm) {
  const auto self = Est(2, 2);
  const auto peer = Est(0, 0, 0.3, 0.1, 0.2);  // u = (1,1)/sqrt2: S = (0.3 + 0.2 + 0.2) / 2 = 0.35
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2.9, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_NEAR(m.r_m2, kVarTwr + 0.35, 1e-12);
  // the receiver's own covariance plays no part in CU
  const auto self2 = Est(2, 2, 5, 1, 5);
  uwb_range_meas_t m2{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2.9, kSigma, &self2, &peer, &m2), UWB_SCHEME_OK);
  EXPECT_DOUBLE_EQ(m2.r_m2, m.r_m2);
}

TEST(UwbScheme, CicuHandComputed) {
  // u = (1, 0), d2 = 4. S(Pj) = 0.0744, S(Pi) = 0.1
  // var1 = 0.0256 + 0.0744 = 0.1  -> a1 = 10
  // var2 = 0.0256 + 0.1 + 0.0744 = 0.2 -> a2 = 5
  // omega = a1 / (a1 + a2) = 2/3
  // a_CI = 2/3*10 + 1/3*5 = 25/3 -> R = 0.12
  // d_CI = (2/3*10*4.6 + 1/3*5*4) / (25/3) = (30.6667 + 6.6667)/8.3333 = 4.48
  const auto self = Est(4, 0, 0.1, 0.3, 0.7);
  const auto peer = Est(0, 0, 0.0744, -0.2, 0.5);
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CICU, 4.6, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_NEAR(m.r_m2, 0.12, 1e-12);
  EXPECT_NEAR(m.z_m, 4.48, 1e-12);
}

TEST(UwbScheme, CicuAt45DegreesWithCrossTerms) {
  const double c = std::sqrt(0.5);
  const auto self = Est(-3 * c, 3 * c, 0.2, -0.05, 0.1);  // u = (-1, 1)/sqrt2, d2 = 3
  const auto peer = Est(0, 0, 0.4, 0.1, 0.3);
  const double sj = (0.4 - 0.2 + 0.3) / 2;   // 0.25
  const double si = (0.2 + 0.1 + 0.1) / 2;   // 0.2
  const double a1 = 1 / (kVarTwr + sj), a2 = 1 / (kVarTwr + si + sj);
  const double w = a1 / (a1 + a2);
  const double aci = w * a1 + (1 - w) * a2;
  const double dci = (w * a1 * 3.3 + (1 - w) * a2 * 3.0) / aci;
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CICU, 3.3, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_NEAR(m.r_m2, 1 / aci, 1e-12);
  EXPECT_NEAR(m.z_m, dci, 1e-12);
  // CI never claims more information than the measurement alone, and the fused
  // value lies between the measured and the predicted range.
  EXPECT_GE(m.r_m2, 1 / (a1 + a2));
  EXPECT_GT(m.z_m, 3.0);
  EXPECT_LT(m.z_m, 3.3);
}

TEST(UwbScheme, CicuWithZeroCovariancesIsMeanOfEqualEstimates) {
  const auto self = Est(0, 3);
  const auto peer = Est(0, 0);
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CICU, 3.4, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  // a1 = a2 -> omega = 1/2, a_CI = a1, d_CI = (3.4 + 3)/2
  EXPECT_NEAR(m.r_m2, kVarTwr, 1e-15);
  EXPECT_NEAR(m.z_m, 3.2, 1e-12);
}

TEST(UwbScheme, OffIsSkipped) {
  const auto self = Est(1, 0), peer = Est(0, 0);
  uwb_range_meas_t m{7, 7};
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_OFF, 1.0, kSigma, &self, &peer, &m), UWB_SCHEME_SKIP_OFF);
  EXPECT_EQ(m.z_m, 7);  // untouched on skip
  EXPECT_EQ(m.r_m2, 7);
}

TEST(UwbScheme, CoincidentEstimatesAreSkippedForEveryScheme) {
  const auto self = Est(1, 1, 0.1, 0, 0.1), peer = Est(1 + 1e-6, 1, 0.1, 0, 0.1);
  for (auto s : {UWB_SCHEME_SIMPLE, UWB_SCHEME_CU, UWB_SCHEME_CICU}) {
    uwb_range_meas_t m{};
    EXPECT_EQ(uwb_scheme_range_meas(s, 0.3, kSigma, &self, &peer, &m), UWB_SCHEME_SKIP_COINCIDENT)
        << uwb_scheme_name(s);
  }
}

TEST(UwbScheme, NonFiniteInputsAreSkipped) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto good_self = Est(2, 0, 0.1, 0, 0.1), good_peer = Est(0, 0, 0.1, 0, 0.1);
  uwb_range_meas_t m{};
  for (auto s : {UWB_SCHEME_SIMPLE, UWB_SCHEME_CU, UWB_SCHEME_CICU}) {
    EXPECT_EQ(uwb_scheme_range_meas(s, nan, kSigma, &good_self, &good_peer, &m), UWB_SCHEME_SKIP_NONFINITE);
    EXPECT_EQ(uwb_scheme_range_meas(s, 2, inf, &good_self, &good_peer, &m), UWB_SCHEME_SKIP_NONFINITE);
    auto bad = Est(nan, 0);
    EXPECT_EQ(uwb_scheme_range_meas(s, 2, kSigma, &bad, &good_peer, &m), UWB_SCHEME_SKIP_NONFINITE);
    bad = Est(0, inf);
    EXPECT_EQ(uwb_scheme_range_meas(s, 2, kSigma, &good_self, &bad, &m), UWB_SCHEME_SKIP_NONFINITE);
  }
  const auto peer_nan_cov = Est(0, 0, 0.1, nan, 0.1);
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2, kSigma, &good_self, &peer_nan_cov, &m),
            UWB_SCHEME_SKIP_NONFINITE);
  const auto self_inf_cov = Est(2, 0, inf, 0, 0.1);
  // CU does not use the receiver's covariance, CI-CU does
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2, kSigma, &self_inf_cov, &good_peer, &m), UWB_SCHEME_OK);
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CICU, 2, kSigma, &self_inf_cov, &good_peer, &m),
            UWB_SCHEME_SKIP_NONFINITE);
}

TEST(UwbScheme, OverflowingCovarianceNeverYieldsNaN) {
  const auto self = Est(2, 0, 1e308, 0, 1e308), peer = Est(0, 0, 1e308, 0, 1e308);
  for (auto s : {UWB_SCHEME_CU, UWB_SCHEME_CICU}) {
    uwb_range_meas_t m{};
    const auto st = uwb_scheme_range_meas(s, 2, kSigma, &self, &peer, &m);
    if (st == UWB_SCHEME_OK) {
      EXPECT_TRUE(std::isfinite(m.z_m) && std::isfinite(m.r_m2) && m.r_m2 > 0);
    } else {
      EXPECT_EQ(st, UWB_SCHEME_SKIP_NONFINITE);
    }
  }
}

TEST(UwbScheme, BadArguments) {
  const auto self = Est(2, 0), peer = Est(0, 0);
  uwb_range_meas_t m{};
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2, 0.0, &self, &peer, &m), UWB_SCHEME_SKIP_BAD_ARG);
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2, -0.1, &self, &peer, &m), UWB_SCHEME_SKIP_BAD_ARG);
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, -0.01, kSigma, &self, &peer, &m), UWB_SCHEME_SKIP_BAD_ARG);
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2, kSigma, nullptr, &peer, &m), UWB_SCHEME_SKIP_BAD_ARG);
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2, kSigma, &self, nullptr, &m), UWB_SCHEME_SKIP_BAD_ARG);
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 2, kSigma, &self, &peer, nullptr), UWB_SCHEME_SKIP_BAD_ARG);
  EXPECT_EQ(uwb_scheme_range_meas(static_cast<uwb_scheme_t>(9), 2, kSigma, &self, &peer, &m),
            UWB_SCHEME_SKIP_BAD_ARG);
  // a zero range is a valid measurement
  EXPECT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 0.0, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
}

TEST(UwbScheme, NonPsdCovarianceIsClampedToZeroInflation) {
  // pxy > sqrt(pxx pyy): S at -45 deg = (0.1 - 2*0.5 + 0.1)/2 < 0
  const double c = std::sqrt(0.5);
  const auto self = Est(c, -c, 0.1, 0.5, 0.1);
  const auto peer = Est(0, 0, 0.1, 0.5, 0.1);
  EXPECT_LT(uwb_directional_variance(0.1, 0.5, 0.1, c, -c), 0.0);
  uwb_range_meas_t m{};
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, 1.0, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_NEAR(m.r_m2, kVarTwr, 1e-15);
  ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CICU, 1.2, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
  EXPECT_NEAR(m.r_m2, kVarTwr, 1e-15);
  EXPECT_NEAR(m.z_m, 1.1, 1e-12);
}

TEST(UwbScheme, OkOutputIsAlwaysFiniteOverAGrid) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-20, 20), var(0, 4), cross(-1, 1), rng_m(0, 40);
  for (int k = 0; k < 5000; k++) {
    const auto self = Est(pos(rng), pos(rng), var(rng), cross(rng), var(rng));
    const auto peer = Est(pos(rng), pos(rng), var(rng), cross(rng), var(rng));
    for (auto s : {UWB_SCHEME_SIMPLE, UWB_SCHEME_CU, UWB_SCHEME_CICU}) {
      uwb_range_meas_t m{};
      if (uwb_scheme_range_meas(s, rng_m(rng), kSigma, &self, &peer, &m) == UWB_SCHEME_OK) {
        ASSERT_TRUE(std::isfinite(m.z_m) && std::isfinite(m.r_m2));
        ASSERT_GE(m.z_m, 0.0);
        ASSERT_GE(m.r_m2, kVarTwr * (1 - 1e-12));
      }
    }
  }
}

TEST(UwbScheme, Names) {
  EXPECT_STREQ(uwb_scheme_name(UWB_SCHEME_OFF), "off");
  EXPECT_STREQ(uwb_scheme_name(UWB_SCHEME_SIMPLE), "simple");
  EXPECT_STREQ(uwb_scheme_name(UWB_SCHEME_CU), "cu");
  EXPECT_STREQ(uwb_scheme_name(UWB_SCHEME_CICU), "cicu");
  EXPECT_STREQ(uwb_scheme_name(static_cast<uwb_scheme_t>(42)), "unknown");
  for (int i = 0; i < UWB_SCHEME_COUNT; i++) {
    uwb_scheme_t s{};
    ASSERT_EQ(uwb_scheme_from_name(uwb_scheme_name(static_cast<uwb_scheme_t>(i)), &s), 0);
    EXPECT_EQ(static_cast<int>(s), i);
  }
  uwb_scheme_t s = UWB_SCHEME_CU;
  EXPECT_EQ(uwb_scheme_from_name("CU", &s), -1);
  EXPECT_EQ(uwb_scheme_from_name("ci-cu", &s), -1);
  EXPECT_EQ(uwb_scheme_from_name(nullptr, &s), -1);
  EXPECT_EQ(s, UWB_SCHEME_CU);
  EXPECT_STREQ(uwb_scheme_status_name(UWB_SCHEME_SKIP_COINCIDENT), "skip_coincident");
}

// uwb_ci_omega: det(P+) / det(P) of the split intersection, from its information form
// P+^-1 = omega P^-1 + h h^T / r (Julier & Uhlmann 2001) by the matrix determinant lemma in the filter's
// whitened coordinates: 1 / (omega^(n-1) (omega + s / r)), r = vf + vp / (1 - omega); not the function's log form.
double CiDetRatio(int n, double s, double vf, double vp, double w) {
  const double r = vf + vp / (1 - w);
  return 1.0 / (std::pow(w, n - 1) * (w + s / r));
}

TEST(UwbScheme, CiOmegaMinimisesTheDeterminantOfTheIntersection) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int fused = 0;
  for (int k = 0; k < 2000; ++k) {
    const int n = 2 + static_cast<int>(8 * u(rng));  // 2 .. 9 states
    const double s = 1e-3 + 2 * u(rng) * u(rng), vf = 0.001 + 0.1 * u(rng), vp = 0.5 * u(rng) * u(rng);
    const double w = uwb_ci_omega(n, s, vf, vp);
    ASSERT_GE(w, 0.0);
    ASSERT_LT(w, 1.0);  // vp > 0: omega = 1 would give the range no weight
    double best = 1.0;  // not fused
    for (int i = 1; i < 20000; ++i) best = std::min(best, CiDetRatio(n, s, vf, vp, i / 20000.0));
    const double got = w > 0.0 ? CiDetRatio(n, s, vf, vp, w) : 1.0;
    EXPECT_LE(got, best * (1 + 1e-9)) << "case " << k << ": omega " << w;
    if (w > 0.0) {
      EXPECT_LT(got, 1.0) << k;  // fused only where it shrinks the covariance
      ++fused;
    }
  }
  EXPECT_GT(fused, 500);  // the test is not of the do-not-fuse branch alone
}

TEST(UwbScheme, CiOmegaIsZeroWhenTheRangeCannotHelp) {
  EXPECT_EQ(uwb_ci_omega(6, 0.0, 0.01, 0.01), 0.0);  // h^T P h = 0: the range sees nothing the filter holds
  EXPECT_EQ(uwb_ci_omega(6, 0.1, 0.0, 0.01), 0.0);  // no fresh noise: not a range the split takes
  EXPECT_EQ(uwb_ci_omega(6, 0.1, 0.01, -1.0), 0.0);
  EXPECT_EQ(uwb_ci_omega(0, 0.1, 0.01, 0.01), 0.0);
  EXPECT_EQ(uwb_ci_omega(6, std::nan(""), 0.01, 0.01), 0.0);
  EXPECT_EQ(uwb_ci_omega(6, 0.1, 0.01, std::numeric_limits<double>::infinity()), 0.0);
  // A peer far less certain than the filter: no omega shrinks det P.
  EXPECT_EQ(uwb_ci_omega(6, 1e-4, 1e-4, 100.0), 0.0);
}

TEST(UwbScheme, CiWithAKnownPeerIsTheKalmanUpdate) {
  EXPECT_EQ(uwb_ci_omega(6, 0.3, 0.01, 0.0), 1.0);  // var_peer = 0 (a static anchor): omega = 1, r = var_fresh
}

// CU noise model: with the receiver at its estimate, the peer's true position
// drawn from N(x_j, P_j) and TWR noise sigma, the range variance is
// sigma^2 + S(P_j) to first order. With 1e5 samples the sampling error of a
// variance is sqrt(2/1e5) = 0.45 % (1 sigma); the linearisation error at 6 m
// with 0.3 m peer std is below 0.2 %. Tolerance: 3 % relative.
TEST(UwbScheme, MonteCarloCuNoiseModelAcrossAngles) {
  std::mt19937_64 rng(20240611);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double pxx = 0.09, pxy = 0.03, pyy = 0.04;  // PSD: det = 0.0027 > 0
  // Cholesky of P for sampling
  const double l11 = std::sqrt(pxx), l21 = pxy / l11, l22 = std::sqrt(pyy - l21 * l21);
  const double dist = 6.0;
  const int samples = 100000;
  for (int deg = 0; deg < 360; deg += 30) {
    const double th = deg * std::acos(-1.0) / 180.0;
    const auto peer = Est(0.5, -1.0, pxx, pxy, pyy);
    const auto self = Est(peer.x_m + dist * std::cos(th), peer.y_m + dist * std::sin(th));
    double sum = 0, sum2 = 0;
    for (int k = 0; k < samples; k++) {
      const double e1 = n01(rng), e2 = n01(rng);
      const double tx = peer.x_m + l11 * e1, ty = peer.y_m + l21 * e1 + l22 * e2;
      const double d = std::hypot(self.x_m - tx, self.y_m - ty) + kSigma * n01(rng);
      sum += d;
      sum2 += d * d;
    }
    const double mean = sum / samples;
    const double var = (sum2 - samples * mean * mean) / (samples - 1);
    uwb_range_meas_t m{};
    ASSERT_EQ(uwb_scheme_range_meas(UWB_SCHEME_CU, mean, kSigma, &self, &peer, &m), UWB_SCHEME_OK);
    EXPECT_NEAR(var / m.r_m2, 1.0, 0.03) << "angle " << deg << " deg: empirical " << var << " model " << m.r_m2;
  }
}

}  // namespace
