// The pairwise hand-offs through upstream's 9-state filter, against Luft's own half of the joint
// update (uwb_pw_respond + uwb_pw_apply_scalar on the scheme's 6-state prior):
// * the distance hand-off (firmware/src/twr/uwb_range_step.c: the anchor relative to the estimate
//   read, firmware/patches' DistanceRelative; unpatched trees): position correction and position
//   covariance equal Luft's to float rounding;
// * the state scalar (firmware/src/twr/uwb_pw_link.c, the patched image: the whole filter's prior
//   and the row h_9 = J^T h): the scheme maths in double gives Luft's correction of the 6 mapped
//   states [p, v, b] to 1e-9, and upstream's float filter gives it to float rounding.
#include <gtest/gtest.h>

#include <cmath>

#include "cf_tape.h"
#include "uwb_pairwise.h"
#include "uwb_pw_link.h"
#include "uwb_range_step.h"

namespace {

using namespace cftest;

struct Drone {
  CfFilter cf;
  uwb_pw_peer_t peer[1];
  uwb_pw_agent_t pw;
  uwb_real x[UWB_PW_N], P[UWB_PW_NN];
  uwb_pos_estimate_t est;
  float z;
  void read() {  // deck B's getEstimate (the patched estimatorKalmanGetPositionCovXY), then the prior
    const CfState s = cf.state();
    est = {s.S[0], s.S[1], s.P[0], s.P[1], s.P[10]};
    z = s.S[2];
    uwb_pw_prior_from_estimate(&est, x, P);
  }
};

// A drone flown for a while, so that its filter carries position-velocity-attitude correlations.
void fly(Drone& d, uint32_t seed, double r_m, double v_mps) {
  const Flight f = circle(seed, r_m, v_mps, 700);
  init(d.cf, f);
  for (const Cmd& c : f.cmds)
    if (c.kind != Cmd::kDist && c.kind != Cmd::kRel) apply(d.cf, c);
}

TEST(Handoff, PositionCorrectionEqualsLuft) {
  std::lock_guard<std::mutex> lock(upstream_lock());
  Drone a, b;  // a requests, b responds
  fly(a, 11, 1.2, 0.6);
  fly(b, 12, 2.5, 0.9);
  const uint8_t ida = 1, idb = 2;
  uwb_pw_agent_init(&a.pw, ida, a.peer, 1, &idb);
  uwb_pw_agent_init(&b.pw, idb, b.peer, 1, &ida);
  a.read();
  b.read();
  uwb_pw_request_t rq{};
  ASSERT_EQ(uwb_pw_begin(&a.pw, 0, 1, a.x, a.P, &rq), UWB_PW_OK);
  const double range = std::hypot(a.est.x_m - b.est.x_m, a.est.y_m - b.est.y_m) + 0.12;  // an informative range
  uwb_pw_report_t rep{};
  uwb_pw_scalar_t u{};
  ASSERT_EQ(uwb_pw_respond(&b.pw, &rq, range, 0.16, b.x, b.P, &rep, &u), UWB_PW_OK);

  // Luft: the own marginal of the joint update on the responder's prior.
  uwb_real xl[UWB_PW_N], Pl[UWB_PW_NN];
  std::copy(b.x, b.x + UWB_PW_N, xl);
  std::copy(b.P, b.P + UWB_PW_NN, Pl);
  ASSERT_EQ(uwb_pw_apply_scalar(&u, xl, Pl), 0);
  const double dx_luft = xl[0] - b.x[0], dy_luft = xl[1] - b.x[1];
  ASSERT_GT(std::hypot(dx_luft, dy_luft), 1e-3);  // a correction worth checking

  // The hand-off, as pw_hand_off makes it, into upstream's filter as the patched queue applies it.
  distanceMeasurement_t dist{};
  uwb_range_meas_t meas{};
  ASSERT_EQ(uwb_range_step_pairwise(&u, &b.est, b.z, ida, &dist, &meas), UWB_STEP_FUSED);
  distanceMeasurement_t rel = dist;
  rel.x = dist.x - static_cast<float>(b.est.x_m);
  rel.y = dist.y - static_cast<float>(b.est.y_m);
  rel.z = 0.0f;
  const CfState before = b.cf.state();
  b.cf.distance_relative(rel);
  const CfState after = b.cf.state();
  const double dx = after.S[0] - before.S[0], dy = after.S[1] - before.S[1];
  // float filter vs the double scheme: agreement to float rounding of the correction and of P
  EXPECT_NEAR(dx, dx_luft, 2e-5 + 1e-3 * std::fabs(dx_luft));
  EXPECT_NEAR(dy, dy_luft, 2e-5 + 1e-3 * std::fabs(dy_luft));
  EXPECT_NEAR(after.P[0], Pl[0], 1e-3 * Pl[0]);
  EXPECT_NEAR(after.P[1], Pl[1], 1e-3 * std::fabs(Pl[0]));
  EXPECT_NEAR(after.P[10], Pl[UWB_PW_N + 1], 1e-3 * Pl[UWB_PW_N + 1]);
  // What the 6-state scheme does not track: the 9-state filter also moves z, velocity and attitude
  // through its correlations although the row is horizontal (issue 21; measured, not asserted).
  RecordProperty("dz_m", std::to_string(after.S[2] - before.S[2]));
  RecordProperty("dv_body_mps", std::to_string(std::hypot(after.S[3] - before.S[3], after.S[4] - before.S[4])));
  RecordProperty("dp_m", std::to_string(std::hypot(dx, dy)));
}

// The whole filter as deck B's getKalman reads it.
uwb_pw_kalman_t snapshot(const CfFilter& f) {
  const CfState s = f.state();
  uwb_pw_kalman_t k{};
  std::copy(s.S.begin(), s.S.end(), k.S);
  std::copy(s.R.begin(), s.R.end(), k.R);
  std::copy(s.P.begin(), s.P.end(), k.P);
  return k;
}

// b's half of an exchange with a, both on the whole filter's prior; b's factor toward a made non-zero
// first (an earlier exchange), with velocity and bias rows conditioned on the position.
struct Exchange {
  uwb_pw_kalman_t kb;
  uwb_real xb[UWB_PW_N], Pb[UWB_PW_NN];
  uwb_pw_scalar_t u{};
};

Exchange exchange(Drone& a, Drone& b) {
  const uint8_t ida = 1, idb = 2;
  uwb_pw_agent_init(&a.pw, ida, a.peer, 1, &idb);
  uwb_pw_agent_init(&b.pw, idb, b.peer, 1, &ida);
  Exchange e;
  const uwb_pw_kalman_t ka = snapshot(a.cf);
  e.kb = snapshot(b.cf);
  uwb_real xa[UWB_PW_N], Pa[UWB_PW_NN];
  uwb_pw_prior_from_kalman(&ka, xa, Pa);
  uwb_pw_prior_from_kalman(&e.kb, e.xb, e.Pb);
  for (int i = 0; i < UWB_PW_NN; ++i) {  // a shared past: small cross-covariance factors
    a.peer[0].sigma[i] = 0.01 * std::sin(1.0 + i);
    b.peer[0].sigma[i] = 0.01 * std::cos(2.0 + i);
  }
  EXPECT_EQ(uwb_pw_condition_on_position(&a.pw, Pa), 0);
  EXPECT_EQ(uwb_pw_condition_on_position(&b.pw, e.Pb), 0);
  uwb_pw_request_t rq{};
  EXPECT_EQ(uwb_pw_begin(&a.pw, 0, 1, xa, Pa, &rq), UWB_PW_OK);
  const double range = std::hypot(xa[0] - e.xb[0], xa[1] - e.xb[1]) + 0.12;
  uwb_pw_report_t rep{};
  EXPECT_EQ(uwb_pw_respond(&b.pw, &rq, range, 0.16, e.xb, e.Pb, &rep, &e.u), UWB_PW_OK);
  return e;
}

TEST(Handoff, StateScalarIsLuftToScheme1e9) {
  std::lock_guard<std::mutex> lock(upstream_lock());
  Drone a, b;
  fly(a, 21, 1.2, 0.6);
  fly(b, 22, 2.5, 0.9);
  const Exchange e = exchange(a, b);
  // Luft on the 6 mapped states
  uwb_real xl[UWB_PW_N], Pl[UWB_PW_NN];
  std::copy(e.xb, e.xb + UWB_PW_N, xl);
  std::copy(e.Pb, e.Pb + UWB_PW_NN, Pl);
  ASSERT_EQ(uwb_pw_apply_scalar(&e.u, xl, Pl), 0);
  ASSERT_GT(std::hypot(xl[0] - e.xb[0], xl[1] - e.xb[1]), 1e-3);  // a correction worth checking
  // With the factors conditioned on the position, Cov(e, nu) = [I; G] c_p, so the row is the position's
  // (w = P^{-1} c): upstream's own correlations move v and the tilt as Luft's v and b rows say.
  for (int i = 2; i < UWB_PW_N; ++i) EXPECT_NEAR(e.u.h[i], 0.0, 1e-9 * (std::fabs(e.u.h[0]) + std::fabs(e.u.h[1])));
  ASSERT_GT(std::fabs(xl[2] - e.xb[2]) + std::fabs(xl[3] - e.xb[3]), 1e-6);  // ... and v does move

  // The hand-off's row over the 9 states, upstream's scalar update written out in double (K = P h / S,
  // x += K nu, P -= K h^T P) on the same snapshot.
  uwb_real h9[UWB_PW_KF_N];
  uwb_pw_kalman_row(&e.kb, &e.u, h9);
  double P9[81], ph[9], s = e.u.r, dx9[9];
  for (int i = 0; i < 81; ++i) P9[i] = e.kb.P[i];
  for (int i = 0; i < 9; ++i) {
    ph[i] = 0;
    for (int k = 0; k < 9; ++k) ph[i] += P9[9 * i + k] * h9[k];
  }
  for (int i = 0; i < 9; ++i) s += h9[i] * ph[i];
  for (int i = 0; i < 9; ++i) dx9[i] = ph[i] / s * e.u.innovation;
  for (int i = 0; i < 81; ++i) P9[i] -= ph[i / 9] * ph[i % 9] / s;
  // ... mapped back by J (its rows: uwb_pw_kalman_row of unit halves) equals Luft's on [p, v, b].
  const uwb_pw_kalman_t& d = e.kb;
  double jdx[UWB_PW_N] = {0};
  for (int i = 0; i < UWB_PW_N; ++i) {
    // rows of J applied to dx9: J's entries from uwb_pw_kalman_row of unit halves
    uwb_pw_scalar_t unit{};
    unit.h[i] = 1;
    uwb_real row[UWB_PW_KF_N];
    uwb_pw_kalman_row(&d, &unit, row);
    for (int a9 = 0; a9 < 9; ++a9) jdx[i] += row[a9] * dx9[a9];
  }
  for (int i = 0; i < UWB_PW_N; ++i)
    EXPECT_NEAR(jdx[i], xl[i] - e.xb[i], 1e-9) << "state " << i;
  // the position covariance after the 9-state update equals Luft's
  EXPECT_NEAR(P9[0], Pl[0], 1e-9);
  EXPECT_NEAR(P9[1], Pl[1], 1e-9);
  EXPECT_NEAR(P9[10], Pl[UWB_PW_N + 1], 1e-9);
}

TEST(Handoff, StateScalarThroughUpstreamsFilter) {
  std::lock_guard<std::mutex> lock(upstream_lock());
  Drone a, b;
  fly(a, 31, 1.2, 0.6);
  fly(b, 32, 2.5, 0.9);
  const Exchange e = exchange(a, b);
  uwb_real xl[UWB_PW_N], Pl[UWB_PW_NN];
  std::copy(e.xb, e.xb + UWB_PW_N, xl);
  std::copy(e.Pb, e.Pb + UWB_PW_NN, Pl);
  ASSERT_EQ(uwb_pw_apply_scalar(&e.u, xl, Pl), 0);
  uwb_real h9[UWB_PW_KF_N];
  uwb_pw_kalman_row(&e.kb, &e.u, h9);
  float h[UWB_PW_KF_N];
  for (int i = 0; i < UWB_PW_KF_N; ++i) h[i] = static_cast<float>(h9[i]);
  const CfState before = b.cf.state();
  b.cf.state_scalar(h, static_cast<float>(e.u.innovation), std::sqrt(static_cast<float>(e.u.r)));
  const CfState after = b.cf.state();
  const double dx = after.S[0] - before.S[0], dy = after.S[1] - before.S[1];
  const double dxl = xl[0] - e.xb[0], dyl = xl[1] - e.xb[1];
  EXPECT_NEAR(dx, dxl, 2e-5 + 1e-3 * std::fabs(dxl));
  EXPECT_NEAR(dy, dyl, 2e-5 + 1e-3 * std::fabs(dyl));
  EXPECT_NEAR(after.P[0], Pl[0], 1e-3 * Pl[0]);
  EXPECT_NEAR(after.P[10], Pl[UWB_PW_N + 1], 1e-3 * Pl[UWB_PW_N + 1]);
  // world velocity moved as Luft's v rows say (J's rows 2, 3: R[0:2, :] of the body velocity)
  const auto wv = [](const CfState& s, int r) {
    return s.R[3 * r] * s.S[3] + s.R[3 * r + 1] * s.S[4] + s.R[3 * r + 2] * s.S[5];
  };
  for (int r = 0; r < 2; ++r) {
    const double dv = wv(after, r) - wv(before, r), dvl = xl[2 + r] - e.xb[2 + r];
    EXPECT_NEAR(dv, dvl, 2e-5 + 1e-2 * std::fabs(dvl)) << "velocity " << r;
  }
}

// uwb_pw_condition_on_position: every own matrix's velocity and bias rows become G times its position
// rows, G = P[vb, p] P[p, p]^{-1}.
TEST(Handoff, ConditionOnPosition) {
  uwb_pw_peer_t peers[2];
  uwb_pw_agent_t pw;
  const uint8_t ids[2] = {4, 5};
  uwb_pw_agent_init(&pw, 3, peers, 2, ids);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < UWB_PW_NN; ++i) peers[j].sigma[i] = std::sin(0.3 * i + j);
  uwb_real P[UWB_PW_NN];
  for (int i = 0; i < UWB_PW_N; ++i)
    for (int k = 0; k < UWB_PW_N; ++k) P[i * UWB_PW_N + k] = (i == k ? 2.0 : 0.0) + 0.1 * std::cos(i + k);
  ASSERT_EQ(uwb_pw_condition_on_position(&pw, P), 0);
  const double det = P[0] * P[7] - P[1] * P[6];
  for (int j = 0; j < 2; ++j)
    for (int r = 2; r < UWB_PW_N; ++r) {
      const double g0 = (P[r * 6] * P[7] - P[r * 6 + 1] * P[1]) / det, g1 = (P[r * 6 + 1] * P[0] - P[r * 6] * P[1]) / det;
      for (int c = 0; c < UWB_PW_N; ++c)
        EXPECT_NEAR(peers[j].sigma[r * 6 + c], g0 * peers[j].sigma[c] + g1 * peers[j].sigma[6 + c], 1e-12);
    }
  uwb_real bad[UWB_PW_NN] = {0};
  EXPECT_EQ(uwb_pw_condition_on_position(&pw, bad), -1);  // P[p, p] not positive definite: refused
}

}  // namespace
