// The drone's whole-filter pairwise prior and row (firmware/src/twr/uwb_pw_link.c) in the image's
// single precision: P = J P_9 J^T and h_9 = J^T h against J written out here from its definition
// (uwb_pw_link.h), for a tilted and yawed drone.
#include <gtest/gtest.h>

#include <cmath>

#include "uwb_pw_link.h"

namespace {

// R = Rz(psi) Ry(theta) Rx(phi), row-major.
void rotation(double phi, double theta, double psi, float R[9]) {
  const double cf = std::cos(phi), sf = std::sin(phi), ct = std::cos(theta), st = std::sin(theta),
               cp = std::cos(psi), sp = std::sin(psi);
  const double r[9] = {cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,
                       sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,
                       -st,     ct * sf,                ct * cf};
  for (int i = 0; i < 9; ++i) R[i] = static_cast<float>(r[i]);
}

// J (6 x 9): p = (x, y); v = R[0:2, :] (px, py, pz); b = g R22 R[0:2, 0:2] (-d1, d0).
void jacobian(const float R[9], double J[6][9]) {
  for (int i = 0; i < 6; ++i)
    for (int a = 0; a < 9; ++a) J[i][a] = 0;
  J[0][0] = J[1][1] = 1;
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 3; ++c) J[2 + r][3 + c] = R[3 * r + c];
    const double g22 = UWB_PW_GRAVITY_MPS2 * R[8];
    J[4 + r][6] = g22 * R[3 * r + 1];   // d0
    J[4 + r][7] = -g22 * R[3 * r + 0];  // d1
  }
}

uwb_pw_kalman_t drone() {
  uwb_pw_kalman_t k{};
  const float S[9] = {1.5f, -2.0f, 0.5f, 0.4f, -0.3f, 0.02f, 0.01f, -0.02f, 0.03f};
  for (int i = 0; i < 9; ++i) k.S[i] = S[i];
  rotation(0.08, -0.05, 0.7, k.R);
  for (int i = 0; i < 9; ++i)  // a positive definite P with correlations everywhere
    for (int j = 0; j < 9; ++j) k.P[9 * i + j] = static_cast<float>((i == j ? 0.05 : 0.0) + 0.004 * std::cos(i - 2.0 * j) * std::cos(j - 2.0 * i));
  return k;
}

TEST(PwLink, PriorIsJPJt) {
  const uwb_pw_kalman_t k = drone();
  uwb_real x[UWB_PW_N], P[UWB_PW_NN];
  uwb_pw_prior_from_kalman(&k, x, P);
  double J[6][9];
  jacobian(k.R, J);
  for (int i = 0; i < 6; ++i) {
    double xi = 0;
    for (int a = 0; a < 9; ++a) xi += J[i][a] * k.S[a];
    EXPECT_NEAR(x[i], i < 4 ? xi : 0.0, 1e-5) << i;  // no bias estimated: b = 0
    for (int j = 0; j < 6; ++j) {
      double pij = 0;
      for (int a = 0; a < 9; ++a)
        for (int b = 0; b < 9; ++b) pij += J[i][a] * k.P[9 * a + b] * J[j][b];
      EXPECT_NEAR(P[i * UWB_PW_N + j], pij, 1e-5 * (1 + std::fabs(pij))) << i << "," << j;
    }
  }
}

TEST(PwLink, RowIsJtH) {
  const uwb_pw_kalman_t k = drone();
  uwb_pw_scalar_t u{};
  const double h[6] = {0.8, -0.6, 0.05, 0.02, -0.01, 0.004};
  for (int i = 0; i < 6; ++i) u.h[i] = static_cast<uwb_real>(h[i]);
  uwb_real h9[UWB_PW_KF_N];
  uwb_pw_kalman_row(&k, &u, h9);
  double J[6][9];
  jacobian(k.R, J);
  for (int a = 0; a < 9; ++a) {
    double e = 0;
    for (int i = 0; i < 6; ++i) e += J[i][a] * h[i];
    EXPECT_NEAR(h9[a], e, 1e-6) << a;
  }
}

// The scheme's second-order term is taken where the prior is the whole filter's (upstream's
// covariance grows to metres outside the anchors' coverage), not with deck B's position estimate.
bool est_hook(void*, uwb_pos_estimate_t* e, float* z_m) {
  *e = uwb_pos_estimate_t{1.5f, -2.0f, 0.05f, 0.0f, 0.05f};
  *z_m = 0.5f;
  return true;
}
bool kalman_hook(void*, uwb_pw_kalman_t* k) {
  *k = drone();
  return true;
}
bool scalar_hook(void*, const float*, float, float) { return true; }

TEST(PwLink, SecondOrderOnTheWholeFilterOnly) {
  static uwb_pw_link_t l;  // static as on the drone (large)
  uwb_pw_link_init(&l, 0, 2);
  EXPECT_EQ(l.agent.second_order, 0);
  uwb_peer_twr_ops_t ops{};
  ops.get_estimate = &est_hook;
  ops.get_kalman = &kalman_hook;
  ops.enqueue_state_scalar = &scalar_hook;
  ASSERT_TRUE(uwb_pw_link_request(&l, &ops, nullptr, 1000, 1, 1));
  EXPECT_EQ(l.full, 1);
  EXPECT_EQ(l.agent.second_order, 1);
  uwb_pw_link_end_request(&l, 2000);
  ops.get_kalman = nullptr;  // deck B's 2-D estimate: the distance hand-off, first order as before
  ASSERT_TRUE(uwb_pw_link_request(&l, &ops, nullptr, 3000, 1, 2));
  EXPECT_EQ(l.full, 0);
  EXPECT_EQ(l.agent.second_order, 0);
}

}  // namespace
