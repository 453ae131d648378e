// Scheme ci through upstream's 9-state filter (firmware/patches: MeasurementTypeDistanceScaled, the
// plain distance update then kalmanCoreScaleCovariance): the result is split covariance intersection
// in information form, P+^-1 = omega P^-1 + h h^T / (sigma^2 + S / (1 - omega)), and its mean
// moves by P+ h nu / (sigma^2 + S / (1 - omega)); a covariance scale that is not a finite inflation
// leaves upstream's distance update as it was, bit for bit.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <limits>

#include "cf_tape.h"
#include "uwb_range_step.h"

namespace {

using namespace cftest;
using M9 = Eigen::Matrix<double, 9, 9>;
using V9 = Eigen::Matrix<double, 9, 1>;

M9 p_of(const CfState& s) {
  M9 P;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) P(i, j) = s.P[static_cast<size_t>(9 * i + j)];
  return P;
}

// A drone flown for a while, so that its filter carries position-velocity-attitude correlations.
void flown(CfFilter& f, uint32_t seed) {
  const Flight fl = circle(seed, 1.5, 0.7, 700);
  init(f, fl);
  for (const Cmd& c : fl.cmds)
    if (c.kind != Cmd::kDist && c.kind != Cmd::kRel) apply(f, c);
}

TEST(CfCi, DistanceScaledIsSplitCiInInformationForm) {
  std::lock_guard<std::mutex> lock(upstream_lock());
  for (uint32_t seed : {41u, 42u, 43u}) {
    for (double omega : {0.95, 0.8, 0.5}) {
      CfFilter f;
      flown(f, seed);
      const CfState before = f.state();
      // a peer 3 m away at our height (deck B's anchor: the peer's estimate, z = own z)
      distanceMeasurement_t d{};
      d.x = before.S[0] + 2.4f, d.y = before.S[1] - 1.8f, d.z = before.S[2];
      const double sigma2 = 0.16 * 0.16, S = 0.05;
      const double r_split = sigma2 + S / (1.0 - omega);
      const double pred = std::sqrt(2.4 * 2.4 + 1.8 * 1.8);
      d.distance = static_cast<float>(pred + 0.07);
      d.stdDev = static_cast<float>(std::sqrt(omega * r_split));
      f.distance_scaled(d, static_cast<float>(1.0 / omega));
      const CfState after = f.state();

      // upstream's row at the state: h = (p - a) / |p - a| over x, y, z
      const double dx = before.S[0] - d.x, dy = before.S[1] - d.y, dz = before.S[2] - d.z;
      const double dn = std::sqrt(dx * dx + dy * dy + dz * dz);
      V9 h = V9::Zero();
      h(0) = dx / dn, h(1) = dy / dn, h(2) = dz / dn;
      const M9 P = p_of(before);
      const M9 info = omega * P.inverse() + h * h.transpose() / r_split;
      const M9 Pref = info.inverse();
      const M9 Pcf = p_of(after);
      for (int i = 0; i < 9; ++i)
        for (int j = 0; j < 9; ++j)
          EXPECT_NEAR(Pcf(i, j), Pref(i, j), 2e-4 * std::sqrt(Pref(i, i) * Pref(j, j)) + 1e-9)
              << "seed " << seed << " omega " << omega << " P(" << i << "," << j << ")";
      // whitened: Pref^-1/2 Pcf Pref^-1/2 = I
      const Eigen::LLT<M9> llt(Pref);
      ASSERT_EQ(llt.info(), Eigen::Success);
      const M9 L = llt.matrixL();
      const M9 W = L.triangularView<Eigen::Lower>().solve(
          L.triangularView<Eigen::Lower>().solve(Pcf).transpose());
      EXPECT_LT((W - M9::Identity()).cwiseAbs().maxCoeff(), 2e-3) << "seed " << seed << " omega " << omega;
      const double nu = d.distance - dn;
      const V9 dxref = Pref * h * nu / r_split;
      for (int i = 0; i < 9; ++i)
        EXPECT_NEAR(after.S[static_cast<size_t>(i)] - before.S[static_cast<size_t>(i)], dxref(i),
                    2e-5 + 2e-3 * std::fabs(dxref(i)))
            << "seed " << seed << " omega " << omega << " S[" << i << "]";
      // symmetric, as upstream keeps it
      for (int i = 0; i < 9; ++i)
        for (int j = 0; j < 9; ++j) EXPECT_EQ(Pcf(i, j), Pcf(j, i));
    }
  }
}

TEST(CfCi, NoInflationLeavesUpstreamsDistanceUpdate) {
  std::lock_guard<std::mutex> lock(upstream_lock());
  for (float scale : {0.0f, 1.0f, 0.5f, -2.0f, std::numeric_limits<float>::quiet_NaN(),
                      std::numeric_limits<float>::infinity()}) {
    CfFilter a, b;
    flown(a, 44);
    flown(b, 44);
    const CfState s0 = a.state();
    distanceMeasurement_t d{};
    d.x = s0.S[0] + 1.0f, d.y = s0.S[1] + 2.0f, d.z = s0.S[2];
    d.distance = 2.3f;
    d.stdDev = 0.2f;
    a.distance(d);
    b.distance_scaled(d, scale);
    const CfState sa = a.state(), sb = b.state();
    EXPECT_EQ(std::memcmp(sa.P.data(), sb.P.data(), sizeof(float) * 81), 0) << scale;
    EXPECT_EQ(std::memcmp(sa.S.data(), sb.S.data(), sizeof(float) * 9), 0) << scale;
  }
}

TEST(CfCi, InflationStaysBoundedAndSymmetric) {
  std::lock_guard<std::mutex> lock(upstream_lock());
  CfFilter f;
  flown(f, 45);
  const CfState s0 = f.state();
  distanceMeasurement_t d{};
  d.x = s0.S[0] + 3.0f, d.y = s0.S[1], d.z = s0.S[2];
  d.distance = 3.0f;
  d.stdDev = 0.2f;
  f.distance_scaled(d, 1e6f);  // 1 / omega at uwb_ci_omega's lowest omega
  const CfState s = f.state();
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      const float p = s.P[static_cast<size_t>(9 * i + j)];
      EXPECT_TRUE(std::isfinite(p));
      EXPECT_LE(p, 100.0f) << "upstream's MAX_COVARIANCE";
      EXPECT_EQ(p, s.P[static_cast<size_t>(9 * j + i)]);
    }
  }
}

}  // namespace
