// The LOS TWR error law (src/radio/twr_noise.h): the Gaussian bit for bit, the tailed law's moments and shape.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "radio/twr_noise.h"
#include "test_util.h"

namespace uwbsim {
namespace {

TEST(TwrNoise, WithoutATailIsTheGaussianDrawBitForBit) {
  const TwrNoiseLaw law{0.16, 0.0, 0.0, 0.25};
  Rng a(7, 1, Purpose::kTwrNoise), b(7, 1, Purpose::kTwrNoise);
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(law.sample_m(a), b.normal(0.16));
  EXPECT_EQ(law.sd_m(), 0.16);
  EXPECT_EQ(law.mean_m(), 0.0);
}

TEST(TwrNoise, TheTailedLawHasItsMomentsAndALateOneSidedTail) {
  // The preset's MILUV fit, rounded: a core N(-0.048, 0.073^2) and 23 % late paths of mean excess 0.25 m.
  const TwrNoiseLaw law{0.073, -0.048, 0.23, 0.25};
  Rng r(3, 2, Purpose::kTwrNoise);
  const int n = 400000;
  std::vector<double> x(n);
  double sum = 0;
  for (double& v : x) sum += (v = law.sample_m(r));
  const double mean = sum / n;
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / (n - 1));
  EXPECT_NEAR(law.mean_m(), -0.048 + 0.23 * 0.25, 1e-12);
  EXPECT_NEAR(mean, law.mean_m(), 4 * law.sd_m() / std::sqrt(n));
  EXPECT_NEAR(sd, law.sd_m(), 0.01 * law.sd_m());
  // One-sided: the lower tail is the core's (P(x < mu - 3 sigma) ~ 0.77 * 0.00135 + the tail's small share),
  // the upper one is the late paths' (P(x > mu + 3 sigma) ~ 0.23 * exp(-0.219 / 0.25) plus the core's).
  const double lo = law.core_mean_m - 3 * law.sigma_m, hi = law.core_mean_m + 3 * law.sigma_m;
  const double p_lo = static_cast<double>(std::count_if(x.begin(), x.end(), [&](double v) { return v < lo; })) / n;
  const double p_hi = static_cast<double>(std::count_if(x.begin(), x.end(), [&](double v) { return v > hi; })) / n;
  EXPECT_LT(p_lo, 0.0025);
  EXPECT_GT(p_hi, 0.08);
  EXPECT_LT(p_hi, 0.12);
}

TEST(TwrNoise, ThePreferencesGiveTheLawAndTheDefaultIsTheThesisGaussian) {
  const TwrNoiseLaw d = twr_noise_law(test::params({}));
  EXPECT_EQ(d.tail_fraction, 0.0);
  EXPECT_EQ(d.core_mean_m, 0.0);
  const Params p = test::params({"sigma_twr_m=0.07", "err_twr_core_mean_m=-0.05", "err_twr_tail_fraction=0.2",
                                 "err_twr_tail_mean_m=0.3"});
  const TwrNoiseLaw l = twr_noise_law(p);
  EXPECT_EQ(l.sigma_m, 0.07);
  EXPECT_EQ(l.core_mean_m, -0.05);
  EXPECT_EQ(l.tail_fraction, 0.2);
  EXPECT_EQ(l.tail_mean_m, 0.3);
  EXPECT_NEAR(l.sd_m(), std::sqrt(0.07 * 0.07 + 0.2 * 1.8 * 0.09), 1e-15);
}

TEST(TwrNoise, ARunWithTheTailIsDeterministicAndDiffersFromTheGaussian) {
  const Params tail = test::params({"agents=3", "duration_s=5", "coverage=full", "scheme=cu", "err_twr_tail_fraction=0.3",
                                    "err_twr_tail_mean_m=0.5"});
  const Params base = test::params({"agents=3", "duration_s=5", "coverage=full", "scheme=cu"});
  const RunResult a = test::run(tail), b = test::run(tail), g = test::run(base);
  EXPECT_EQ(a.trace_hash, b.trace_hash);
  EXPECT_NE(a.trace_hash, g.trace_hash);
}

}  // namespace
}  // namespace uwbsim
