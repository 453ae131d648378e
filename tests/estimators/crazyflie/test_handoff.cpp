// The pairwise hand-off (firmware/src/twr/uwb_range_step.c, as uwb_peer_twr.c's pw_hand_off calls
// it: the anchor relative to the estimate read, firmware/patches' DistanceRelative) through
// upstream's 9-state filter: its position correction and position covariance equal Luft's own
// half of the joint update (uwb_pw_respond + uwb_pw_apply_scalar on the 6-state prior).
#include <gtest/gtest.h>

#include <cmath>

#include "cf_tape.h"
#include "uwb_pairwise.h"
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

}  // namespace
