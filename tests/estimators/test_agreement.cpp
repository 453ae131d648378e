// The estimator seam (issue 21 item 5): implementations agree where they must. On the same
// EstimatorInput records (the tape), the agent's own filter (estimator=uwbsim) and the joint filter
// (src/beacons/central/joint_filter.h) are one filter at n = 1; at n = 2 the pairwise scheme's two
// halves are the joint filter's one update; and the tape read back reproduces the run bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "beacons/central/joint_filter.h"
#include "estimators/estimator.h"
#include "estimators/tape.h"
#include "estimators/uwbsim/uwbsim.h"
#include "test_util.h"

namespace uwbsim {
namespace {

// Records every agent's tape and its start.
class TapeRecorder final : public Observer {
 public:
  bool wants_epochs() const override { return false; }
  bool on_epoch(int64_t, const std::vector<AgentView>&, const std::vector<MeasurementEvent>&) override { return true; }
  void on_start(const std::vector<AgentView>& a) override {
    start = a;
    tape.assign(a.size(), {});
  }
  bool wants_tape() const override { return true; }
  void on_tape(const std::vector<const std::vector<TapeStep>*>& t) override {
    for (size_t i = 0; i < t.size(); ++i) tape[i].insert(tape[i].end(), t[i]->begin(), t[i]->end());
  }
  std::vector<AgentView> start;
  std::vector<std::vector<TapeStep>> tape;
};

EstimatorStart start_of(const Scenario& s, const AgentView& v) {
  const Params& p = s.prefs;
  return {v.est_x_m, v.est_y_m, v.est_vx_mps, v.est_vy_mps, p.ekf_init_sigma_pos_m, p.ekf_init_sigma_vel_mps,
          p.ekf_accel_bias_sigma_mps2};
}

double rel(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

// The largest relative gap between agent i's block of the joint filter and a local filter.
double gap(const CentralEkf& f, int i, const Ekf& e) {
  const Ekf::Vec x = f.block(i);
  const Ekf::Mat P = f.block_cov(i);
  double g = 0;
  for (int k = 0; k < Ekf::kN; ++k) {
    g = std::max(g, rel(x(k), e.x()(k)));
    for (int l = 0; l < Ekf::kN; ++l) g = std::max(g, rel(P(k, l), e.P()(k, l)));
  }
  return g;
}

TEST(EstimatorSeam, TheTapeReadBackReproducesTheRunAndLocalEqualsJointAtOneAgent) {
  for (const char* cov : {"coverage=limited", "coverage=full"}) {
    const auto s = test::scenario({"agents=1", "duration_s=20", cov});
    TapeRecorder rec;
    RunOptions opt;
    opt.observers.push_back(&rec);
    run_scenario(*s, opt);
    ASSERT_EQ(rec.tape.size(), 1u);
    const std::vector<TapeStep>& tape = rec.tape[0];
    ASSERT_EQ(tape.size(), static_cast<size_t>(20 * s->prefs.ekf_hz));
    const EstimatorStart st = start_of(*s, rec.start[0]);
    std::unique_ptr<AgentEstimator> local = s->estimator->make(*s, 0, st);
    JointFilter joint(*s, {initial_ekf(st)}, s->prefs.ekf_sigma_twr_m * s->prefs.ekf_sigma_twr_m);
    AgentResult counts, joint_counts;
    PeerCheckState check, joint_check;
    std::vector<EstimatorBooks> books{{joint_counts, joint_check, nullptr, -1}};
    double worst = 0;
    int64_t tdoa = 0;
    for (const TapeStep& step : tape) {
      EstimatorBooks b{counts, check, nullptr, -1};
      local->step(step.input, b);
      joint.step({&step.input}, &books);
      const Ekf& e = local->estimate();
      // The tape read back: the very bits of the run (the replay's claim, here through the interface).
      ASSERT_EQ(e.px(), step.est_x_m);
      ASSERT_EQ(e.py(), step.est_y_m);
      ASSERT_EQ(e.pxx(), step.pxx);
      ASSERT_EQ(e.pxy(), step.pxy);
      ASSERT_EQ(e.pyy(), step.pyy);
      worst = std::max(worst, gap(joint.filter(), 0, e));
      tdoa += step.input.tdoa;
    }
    EXPECT_GE(tdoa, 100) << cov;  // the filters were updated, not only predicted
    EXPECT_EQ(counts.tdoa_applied, joint_counts.tdoa_applied) << cov;
    EXPECT_LT(worst, 1e-9) << cov << ": local vs joint at n = 1, largest relative gap " << worst;
  }
}

// The pairwise scheme (SPEC 5.2) at n = 2 against the joint filter on the same records: predictions
// at both agents, TDOA pairs, and exchanges whose two halves are applied with no step in between. In a
// run the responder applies its half at the epoch's end and the requester at its next EKF tick, so a
// run is not this sequence; firmware/tests' DelayedRequesterHalfEqualsClonedJointFilter covers that
// on the C code. Returns the largest relative gap of either agent's block over the sequence.
double pairwise_vs_joint(bool tdoa_after_first_exchange, int64_t& exchanges) {
  const auto s = test::scenario({"agents=2", "scheme=pairwise", "ranging_hz=10", "coverage=full"});
  const Params& p = s->prefs;
  const EstimatorStart st0{0.3, -0.2, 0.1, 0.0, p.ekf_init_sigma_pos_m, p.ekf_init_sigma_vel_mps, p.ekf_accel_bias_sigma_mps2};
  const EstimatorStart st1{2.1, 1.4, -0.1, 0.05, p.ekf_init_sigma_pos_m, p.ekf_init_sigma_vel_mps, p.ekf_accel_bias_sigma_mps2};
  std::unique_ptr<AgentEstimator> e[2] = {s->estimator->make(*s, 0, st0), s->estimator->make(*s, 1, st1)};
  JointFilter joint(*s, {initial_ekf(st0), initial_ekf(st1)}, p.ekf_sigma_twr_m * p.ekf_sigma_twr_m);
  AgentResult c[2], jc[2];
  PeerCheckState k[2], jk[2];
  std::vector<EstimatorBooks> jb{{jc[0], jk[0], nullptr, -1}, {jc[1], jk[1], nullptr, -1}};
  const double truth[2][2] = {{0.35, -0.25}, {2.0, 1.5}};
  double worst = 0;
  Rng noise(7, 0, Purpose::kTwrNoise);
  exchanges = 0;
  for (int64_t t = 1; t <= 400; ++t) {
    EstimatorInput in[2];
    for (int i = 0; i < 2; ++i) {  // a prediction, and a TDOA pair every 5th tick
      in[i].tick = t;
      in[i].agent = i;
      in[i].ax_mps2 = 0.02 * std::sin(0.01 * t + i);
      in[i].ay_mps2 = -0.03 * std::cos(0.02 * t);
      in[i].dt_s = 0.004;
      if (t % 5 == i && (tdoa_after_first_exchange || t < 10)) {
        const int ai = static_cast<int>(t / 5) % s->n_anchors(), aj = (ai + 1) % s->n_anchors();
        const Point2& A = p.anchors[static_cast<size_t>(ai)];
        const Point2& B = p.anchors[static_cast<size_t>(aj)];
        const double d = std::hypot(truth[i][0] - B.x_m, truth[i][1] - B.y_m) - std::hypot(truth[i][0] - A.x_m, truth[i][1] - A.y_m);
        in[i].tdoa = true;
        in[i].tdoa_pair = {ai, aj, d + noise.normal(0.1)};
      }
      EstimatorBooks b{c[i], k[i], nullptr, -1};
      e[i]->step(in[i], b);
    }
    joint.step({&in[0], &in[1]}, &jb);
    if (t % 10 == 0) {  // an exchange, requester r = 0 or 1 in turn
      const int r = static_cast<int>(t / 10) % 2, q = 1 - r;
      TwrRequest req{t, r, q, truth[r][0], truth[r][1]};
      EXPECT_TRUE(e[r]->begin_request(req));
      TwrDelivery d{};
      d.deliver_tick = t;
      d.sender = q;
      d.range_m = std::hypot(truth[r][0] - truth[q][0], truth[r][1] - truth[q][1]) + noise.normal(p.sigma_twr_m);
      EstimatorBooks rb{c[q], k[q], nullptr, -1};
      NoReply abort = NoReply::kNotApplied;
      EXPECT_EQ(e[q]->respond(req, TwrRefusal::kNone, d, rb, abort), TwrRefusal::kNone);  // its half, now
      EstimatorInput fin[2];
      fin[0].tick = fin[1].tick = t;
      fin[0].agent = 0;
      fin[1].agent = 1;
      fin[r].twr.push_back(d);
      EstimatorBooks b{c[r], k[r], nullptr, -1};
      e[r]->step(fin[r], b);  // our half: no prediction, no TDOA
      joint.step({&fin[0], &fin[1]}, &jb);
      ++exchanges;
    }
    for (int i = 0; i < 2; ++i) worst = std::max(worst, gap(joint.filter(), i, e[i]->estimate()));
  }
  EXPECT_EQ(c[0].twr_applied + c[1].twr_applied, 2 * exchanges);  // both ends of every exchange
  EXPECT_EQ(jc[0].twr_applied + jc[1].twr_applied, exchanges);
  return worst;
}

TEST(EstimatorSeam, PairwiseEqualsTheJointFilterAtTwoAgents) {
  int64_t exchanges = 0;
  // Predictions and exchanges (TDOA only before the pair is correlated): the pairwise scheme is the
  // joint filter. Not to 1e-9: each exchange's state and covariance travel as float32 in the v2 frames
  // (uwb_peer_msg.h, as on the radio), so each end linearises at the other's float-rounded estimate and
  // weighs with its float-rounded covariance column, the joint filter with the doubles; the gap is that
  // rounding (float epsilon 1.2e-7). The C code without the wire equals the joint filter to 1e-9
  // (tests/firmware/test_uwb_pairwise.cpp, TwoAgents.EqualsCentralisedJointEkf).
  const double exact = pairwise_vs_joint(false, exchanges);
  EXPECT_EQ(exchanges, 40);
  EXPECT_LT(exact, 1e-6) << "pairwise vs joint at n = 2, largest relative gap";
  // A private update (TDOA) once the pair is correlated: Luft's scheme corrects its own block and its
  // factors, not the peer's estimate, which the joint filter moves through the cross-covariance. So
  // the two differ by construction, and the test can tell them apart.
  const double luft = pairwise_vs_joint(true, exchanges);
  EXPECT_GT(luft, 100 * exact) << "private updates after the first exchange";
  std::printf("pairwise vs joint at n = 2, largest relative gap: %.3g (no private update once correlated), "
              "%.3g (TDOA throughout)\n", exact, luft);
}

}  // namespace
}  // namespace uwbsim
