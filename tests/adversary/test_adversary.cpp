// The adversary model and the peer defences (issue 24, src/adversary/, src/radio/peer_link.*,
// docs/security.md): each attack does what it says, the MAC and counter drop every forged and
// replayed frame, the per-peer test excludes a liar fast and never an honest peer, and every engine
// gives the same bits.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "adversary/adversary.h"
#include "adversary/peer_check.h"
#include "estimators/tape.h"
#include "radio/peer_link.h"
#include "radio/twr_measurement.h"
#include "test_util.h"
#include "uwbsim/error.h"
#include "uwbsim/rng.h"

namespace uwbsim {
namespace {

// 8 agents, limited coverage, 10 Hz (the scenario), shortened to keep the tests fast.
Params scene(const std::string& scheme, std::initializer_list<std::string> more) {
  Params p = test::params({"agents=8", "coverage=limited", "ranging_hz=10", "duration_s=20", "engine=serial"});
  apply_override(p, "scheme=" + scheme, "test");
  for (const std::string& s : more) apply_override(p, s, "test");
  return p;
}

// The honest agents' RMSE over the run (every agent has the same number of samples).
double honest_rmse(const RunResult& r, int liar) {
  double s = 0;
  int n = 0;
  for (const AgentResult& a : r.per_agent)
    if (a.id != liar) {
      s += a.rmse_m * a.rmse_m;
      ++n;
    }
  return std::sqrt(s / n);
}

std::string compile_error(std::initializer_list<std::string> sets) {
  Params p = test::params({"agents=8"});
  for (const std::string& s : sets) apply_override(p, s, "cmdline");
  try {
    compile_scenario(p, "test");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Adversary, PreferencesAreCheckedAtTheEdge) {
  EXPECT_NE(compile_error({"adversary=liar"}).find("'adversary_agents': no agent named"), std::string::npos);
  EXPECT_NE(compile_error({"adversary=liar", "adversary_agents=8"}).find("agent 8 does not exist"), std::string::npos);
  EXPECT_NE(compile_error({"adversary=liar", "adversary_agents=2,x"}).find("'x' is not an agent id"), std::string::npos);
  EXPECT_NE(compile_error({"adversary=liar", "adversary_agents=-1"}).find("is not an agent id"), std::string::npos);
  EXPECT_NE(compile_error({"adversary=jam", "adversary_agents=2,2"}).find("given twice"), std::string::npos);
  EXPECT_NE(compile_error({"adversary=jam", "adversary_agents=0,1,2,3,4,5,6,7"}).find("at least one honest agent"),
            std::string::npos);
  EXPECT_NE(compile_error({"adversary=liar", "adversary_agents=3", "adversary_start_s=65"}).find("'adversary_start_s'"),
            std::string::npos);
  EXPECT_NE(compile_error({"adversary=liar", "adversary_agents=3", "scheme=central"}).find("sends no peer messages"),
            std::string::npos);
  EXPECT_EQ(compile_error({"adversary=forge", "adversary_agents=3", "scheme=pairwise"}), "");  // its v2 frames (bystander.h)
  EXPECT_EQ(compile_error({"adversary=replay", "adversary_agents=3", "scheme=pairwise"}), "");
  EXPECT_NE(compile_error({"adversary=liar", "adversary_agents=3", "adversary_offset_m=0"}).find("tells the truth"),
            std::string::npos);
  EXPECT_NE(compile_error({"adversary=jam", "adversary_agents=3", "adversary_jam_loss=0"}).find("drops nothing"),
            std::string::npos);
  EXPECT_EQ(compile_error({"adversary=off", "adversary_agents=99"}), "");  // not read while off
  EXPECT_EQ(compile_error({"adversary=range_offset", "adversary_agents= 1, 5", "adversary_offset_m=-0.5"}), "");
  Params p = test::params();
  EXPECT_THROW(apply_override(p, "adversary=spoof", "cmdline"), InputError);
  EXPECT_THROW(apply_override(p, "adversary_jam_loss=1.5", "cmdline"), InputError);
  EXPECT_THROW(apply_override(p, "peer_check_window=0", "cmdline"), InputError);
  EXPECT_THROW(apply_override(p, "peer_auth=maybe", "cmdline"), InputError);
}

TEST(Adversary, BadAdversaryOnTheCommandLineExitsWith2NamingTheKey) {
  const auto r = test::run_shell("'" + test::binary() + "' 8 --quiet --set adversary=liar --set adversary_agents=9 2>&1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("'adversary_agents'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ids 0..7"), std::string::npos) << r.out;
}

TEST(Adversary, LiarOffsetAndCovariance) {
  const auto s = test::scenario({"agents=4", "adversary=liar", "adversary_agents=1", "adversary_offset_m=5",
                                 "adversary_angle_deg=90", "adversary_var_m2=1e-6", "adversary_drift_mps=0.5",
                                 "adversary_start_s=2"});
  const AdversarySettings& a = *s->adversary;
  EXPECT_FALSE(a.lies(1, 1999));
  EXPECT_TRUE(a.lies(1, 2000));
  EXPECT_FALSE(a.lies(0, 5000));
  double x = 1, y = 2, pxx = 0.3, pxy = 0.1, pyy = 0.2;
  a.lie(4000, x, y, pxx, pxy, pyy);  // 2 s after the start: 5 + 0.5 * 2 = 6 m along +y
  EXPECT_NEAR(x, 1.0, 1e-12);
  EXPECT_NEAR(y, 8.0, 1e-12);
  EXPECT_EQ(pxx, 1e-6);
  EXPECT_EQ(pxy, 0.0);
  EXPECT_EQ(pyy, 1e-6);
  // What the liar's dynamic anchor sends through the codec.
  DynamicAnchor d(*s, 1);
  TwrDelivery out{};
  ASSERT_EQ(d.answer(*s, {2000, 0, 1, 0.0, 0.0}, {3, 0, 3.0, 0.5, 0.04, 0, 0.04}, 4, out), TwrRefusal::kNone);
  EXPECT_NEAR(out.peer_x_m, 3.0, 1e-6);
  EXPECT_NEAR(out.peer_y_m, 5.5, 1e-6);
  EXPECT_NEAR(out.peer_pxx, 1e-6, 1e-12);
}

TEST(Adversary, RangeOffsetLengthensTheAttackedLinksOnly) {
  const auto s = test::scenario({"agents=4", "adversary=range_offset", "adversary_agents=2", "adversary_offset_m=1.5",
                                 "sigma_twr_m=0"});
  const AgentPub pub{3, 4, 3, 4, 0.01, 0, 0.01};
  DynamicAnchor attacked(*s, 2), honest(*s, 3);
  TwrDelivery out{};
  ASSERT_EQ(attacked.answer(*s, {100, 0, 2, 0.0, 0.0}, pub, 4, out), TwrRefusal::kNone);
  EXPECT_NEAR(out.range_m, 6.5, 1e-12);  // 5 m + 1.5 m
  ASSERT_EQ(honest.answer(*s, {100, 0, 3, 0.0, 0.0}, pub, 4, out), TwrRefusal::kNone);
  EXPECT_NEAR(out.range_m, 5.0, 1e-12);
  ASSERT_EQ(honest.answer(*s, {5000, 2, 3, 0.0, 0.0}, pub, 4, out), TwrRefusal::kNone);  // the requester attacked
  EXPECT_NEAR(out.range_m, 6.5, 1e-12);
  const auto neg = test::scenario({"agents=4", "adversary=range_offset", "adversary_agents=2", "adversary_offset_m=-9",
                                   "sigma_twr_m=0"});
  DynamicAnchor shortened(*neg, 2);
  ASSERT_EQ(shortened.answer(*neg, {100, 0, 2, 0.0, 0.0}, pub, 4, out), TwrRefusal::kNone);
  EXPECT_EQ(out.range_m, 0.0);  // never below zero
}

TEST(Adversary, JammerDropsItsShareOfTheAttackedExchanges) {
  const RunResult r = test::run(scene("cicu", {"adversary=jam", "adversary_agents=5", "adversary_jam_loss=0.5"}));
  int64_t lost_attacked = 0, answered = 0, lost_other = 0;
  for (const AgentResult& a : r.per_agent) {
    (a.id == 5 ? lost_attacked : lost_other) += a.twr_no_reply_lost;
    answered += a.twr_applied;
  }
  // Agent 5's own requests (all exposed) and 1/7 of everyone else's are jammed at 50 %.
  EXPECT_GT(lost_attacked, 60);
  EXPECT_GT(lost_other, 60);
  EXPECT_GT(answered, 0);
  const double share = static_cast<double>(lost_attacked) / (200.0);  // 20 s x 10 Hz requests of agent 5
  EXPECT_NEAR(share, 0.5, 0.12);
}

// Broadcast swarm ranging (issue 23) under the adversaries that act at the agents' own radios
// (src/radio/airtime/broadcast_node.cpp); a bystander's frames are not on its air-time radio.
TEST(Adversary, OnBroadcastOnlyTheBystanderIsRefused) {
  for (const char* m : {"replay", "forge"}) {
    const std::string e = compile_error({"ranging_protocol=broadcast", "scheme=cu", std::string("adversary=") + m,
                                         "adversary_agents=3"});
    EXPECT_NE(e.find("bystander"), std::string::npos) << e;
  }
  for (const char* m : {"liar", "range_offset", "jam"})
    EXPECT_EQ(compile_error({"ranging_protocol=broadcast", "scheme=cu", std::string("adversary=") + m,
                             "adversary_agents=3"}),
              "");
}

// Every broadcast range a receiver is given, beside the true distance between the two agents at that tick.
struct BroadcastRanges : Observer {
  struct Range {
    int receiver, sender;
    double range_m, true_m;
  };
  std::vector<Range> ranges;
  bool wants_epochs() const override { return false; }
  bool on_epoch(int64_t, const std::vector<AgentView>&, const std::vector<MeasurementEvent>&) override { return false; }
  bool wants_tape() const override { return true; }
  void on_tape(const std::vector<const std::vector<TapeStep>*>& t) override {
    for (size_t k = 0; k < t[0]->size(); ++k)
      for (size_t i = 0; i < t.size(); ++i)
        for (const TwrDelivery& d : (*t[i])[k].input.twr) {
          const Kinematics& a = (*t[i])[k].input.truth;
          const Kinematics& b = (*t[static_cast<size_t>(d.sender)])[k].input.truth;
          ranges.push_back({static_cast<int>(i), d.sender, d.range_m, std::hypot(a.x_m - b.x_m, a.y_m - b.y_m)});
        }
  }
};

TEST(Adversary, OnBroadcastARangeOffsetLengthensTheAttackedLinksOnly) {
  BroadcastRanges obs;
  RunOptions o;
  o.observers.push_back(&obs);
  test::run(scene("simple", {"ranging_protocol=broadcast", "sigma_twr_m=0", "duration_s=5", "adversary=range_offset",
                             "adversary_agents=3", "adversary_offset_m=1.5"}),
            o);
  int attacked = 0, honest = 0;
  double sum_attacked = 0, sum_honest = 0;
  for (const BroadcastRanges::Range& r : obs.ranges) {
    // The range is of the frames' instants, up to two periods and a delivery before this tick: the agents'
    // motion since then moves it by centimetres, never by the offset.
    const bool hit = r.sender == 3 || r.receiver == 3;
    EXPECT_NEAR(r.range_m - r.true_m, hit ? 1.5 : 0.0, 0.25) << r.receiver << " from " << r.sender;
    (hit ? sum_attacked : sum_honest) += r.range_m - r.true_m;
    ++(hit ? attacked : honest);
  }
  ASSERT_GT(attacked, 20);
  ASSERT_GT(honest, 100);
  EXPECT_NEAR(sum_attacked / attacked, 1.5, 0.03);
  EXPECT_NEAR(sum_honest / honest, 0.0, 0.03);
}

TEST(Adversary, OnBroadcastTheJammerDropsItsShareOfTheFrames) {
  const RunResult r = test::run(scene("cu", {"ranging_protocol=broadcast", "adversary=jam", "adversary_agents=5",
                                             "adversary_jam_loss=0.5"}));
  const RunResult clear = test::run(scene("cu", {"ranging_protocol=broadcast"}));
  int64_t lost_attacked = 0, lost_other = 0, clear_lost = 0;
  for (const AgentResult& a : r.per_agent) (a.id == 5 ? lost_attacked : lost_other) += a.twr_no_reply_lost;
  for (const AgentResult& a : clear.per_agent) clear_lost += a.twr_no_reply_lost;
  EXPECT_EQ(clear_lost, 0);
  // Agent 5 loses half of what it hears from its 7 peers; each of them half of agent 5's frames.
  EXPECT_GT(lost_attacked, 0);
  EXPECT_NEAR(static_cast<double>(lost_other) / static_cast<double>(lost_attacked), 1.0, 0.15);
}

TEST(Adversary, OnBroadcastALiarIsExcludedAtItsFirstRangeAndNoneOfItsRangesFused) {
  for (const char* scheme : {"simple", "cu", "cicu"}) {
    SCOPED_TRACE(scheme);
    const RunResult honest = test::run(scene(scheme, {"ranging_protocol=broadcast"}));
    const RunResult hurt = test::run(scene(scheme, {"ranging_protocol=broadcast", "adversary=liar", "adversary_agents=3",
                                                    "adversary_var_m2=1e-6"}));
    const RunResult defended = test::run(scene(scheme, {"ranging_protocol=broadcast", "adversary=liar",
                                                        "adversary_agents=3", "adversary_var_m2=1e-6", "peer_check=on"}));
    EXPECT_GT(honest_rmse(hurt, 3), 3 * honest_rmse(honest, 3));
    EXPECT_LT(honest_rmse(defended, 3), 1.5 * honest_rmse(honest, 3));
    // The liar lies in what it sends, not to itself: its own ranges keep its estimate (1.4 m off when its
    // frames' false position also reached its own range alignment).
    EXPECT_LT(defended.per_agent[3].rmse_m, 3 * honest.per_agent[3].rmse_m);
    for (const AgentResult& a : defended.per_agent) {
      if (a.id == 3) continue;
      ASSERT_FALSE(a.blocked_peers.empty()) << "agent " << a.id;
      EXPECT_EQ(a.blocked_peers[0].peer, 3) << "agent " << a.id;
      EXPECT_LE(a.blocked_peers[0].at_s, 2.0) << "agent " << a.id;
      EXPECT_EQ(a.twr_fused_adversary, 0) << "agent " << a.id;
    }
  }
}

TEST(PeerCheck, NisOfARange) {
  // Peer 3 m along +x with the range 0.5 m too long: nu = 0.5, S = 0.04 + 0.01 + 0.0256 along x.
  const double nis = peer_nis(3.5, 0.16, 0, 0, 0.04, 0, 9, 3, 0, 0.01, 0, 9);
  EXPECT_NEAR(nis, 0.25 / (0.04 + 0.01 + 0.0256), 1e-12);
  EXPECT_EQ(peer_nis(1, 0.16, 1, 1, 0.1, 0, 0.1, 1, 1, 0.1, 0, 0.1), -1);  // coinciding estimates
}

TEST(PeerCheck, BlocksOnTheWindowAndReadmitsWhenItPasses) {
  PeerCheckSettings s;
  s.on = true;
  s.window = 4;
  s.nis_mean = 10;  // bound: a window sum of 40
  s.probe_every = 3;
  PeerCheckState st;
  EXPECT_TRUE(peer_check(s, st, 5, 100, 1000, 30));   // sum 30
  EXPECT_FALSE(peer_check(s, st, 5, 200, 1000, 15));  // sum 45 > 40: excluded, this range not fused
  EXPECT_TRUE(peer_blocked(st, 5));
  EXPECT_FALSE(peer_blocked(st, 6));
  ASSERT_EQ(st.blocks.size(), 1u);
  EXPECT_EQ(st.blocks[0].peer, 5);
  EXPECT_DOUBLE_EQ(st.blocks[0].at_s, 0.2);
  EXPECT_TRUE(peer_check(s, st, 6, 250, 1000, 35));  // another peer has its own window
  // While excluded, tested but not fused; its turns: every third one.
  EXPECT_FALSE(peer_turn(s, st, 5));
  EXPECT_FALSE(peer_turn(s, st, 5));
  EXPECT_TRUE(peer_turn(s, st, 5));
  EXPECT_TRUE(peer_turn(s, st, 6));
  EXPECT_FALSE(peer_check(s, st, 5, 300, 1000, 1));  // window 30, 15, 1: not full yet
  EXPECT_FALSE(peer_check(s, st, 5, 400, 1000, 1));  // full: 30 + 15 + 1 + 1 = 47
  EXPECT_TRUE(peer_check(s, st, 5, 500, 1000, 1));  // 15 + 1 + 1 + 1 = 18 <= 40: readmitted, and this range fused
  EXPECT_FALSE(peer_blocked(st, 5));
  EXPECT_DOUBLE_EQ(st.blocks[0].until_s, 0.5);
  EXPECT_TRUE(peer_check(s, st, 5, 600, 1000, 1));
  EXPECT_EQ(st.excluded, 3);
  EXPECT_EQ(st.tested, 7);
  EXPECT_TRUE(peer_check(s, st, 5, 700, 1000, -1));  // untestable: judged by the window as it stands
  EXPECT_EQ(st.tested, 7);
}

TEST(PeerCheck, ChiSquareTailAndQuantileMatchTheTables) {
  // k = 2 has the closed form exp(-x/2); the others against published quantiles (Abramowitz & Stegun 26.4).
  EXPECT_NEAR(chi2_upper_tail(2, 3.0), std::exp(-1.5), 1e-15);
  EXPECT_NEAR(chi2_quantile_upper(2, 1e-8), -2 * std::log(1e-8), 1e-9);
  EXPECT_NEAR(chi2_quantile_upper(1, 0.05), 3.841459, 1e-6);
  EXPECT_NEAR(chi2_quantile_upper(1, 0.001), 10.827566, 1e-6);
  EXPECT_NEAR(chi2_quantile_upper(4, 0.01), 13.276704, 1e-6);
  EXPECT_NEAR(chi2_quantile_upper(5, 0.001), 20.515006, 1e-6);
  EXPECT_NEAR(chi2_quantile_upper(30, 0.05), 43.772972, 1e-6);
  EXPECT_DOUBLE_EQ(chi2_upper_tail(3, 0), 1.0);
}

TEST(PeerCheck, Chi2RuleScalesByTheOtherPeersAndTestsTheFirstRange) {
  PeerCheckSettings s;
  s.on = true;
  s.chi2 = true;
  s.window = 3;
  s.alpha = 1e-3;
  for (int k = 1; k <= s.window; ++k) s.bound.push_back(chi2_quantile_upper(k, s.alpha));
  PeerCheckState st;
  EXPECT_DOUBLE_EQ(peer_check_scale(st, 1), 1.0);  // nothing heard yet
  // A first range over chi2_1's quantile (10.83) is refused before it is ever fused.
  EXPECT_FALSE(peer_check(s, st, 1, 100, 1000, 11.0));
  EXPECT_TRUE(peer_blocked(st, 1));
  // Other peers' windows set the scale (mean NIS, at least 1); the tested peer's own and excluded ones do not.
  EXPECT_TRUE(peer_check(s, st, 2, 200, 1000, 4.0));
  EXPECT_TRUE(peer_check(s, st, 3, 300, 1000, 2.0));
  EXPECT_DOUBLE_EQ(peer_check_scale(st, 2), 2.0);  // peer 3's 2.0; peer 1 is excluded
  EXPECT_DOUBLE_EQ(peer_check_scale(st, 3), 4.0);
  EXPECT_DOUBLE_EQ(peer_check_scale(st, 4), 3.0);
  // Peer 4: 30 / 3 = 10 <= 10.83 passes at k = 1 under that scale; 70 / 3 does not at k = 2 (13.82).
  EXPECT_TRUE(peer_check(s, st, 4, 400, 1000, 30.0));
  EXPECT_FALSE(peer_check(s, st, 4, 500, 1000, 40.0));
  // An agent whose other pairs are consistent (mean < 1) is tested at chi2's own quantile.
  PeerCheckState st2;
  EXPECT_TRUE(peer_check(s, st2, 2, 100, 1000, 0.2));
  EXPECT_DOUBLE_EQ(peer_check_scale(st2, 5), 1.0);
}

TEST(PeerCheck, TheDefaultRuleIsTheFixedOneAndTheChi2BoundIsDerived) {
  Params p = test::params({"agents=8", "ranging_hz=10", "peer_check=on"});
  EXPECT_FALSE(compile_scenario(p, "test")->peer_check->chi2);
  apply_override(p, "peer_check_rule=chi2", "test");
  const auto sc = compile_scenario(p, "test");
  // 1e-3 false exclusions per agent-hour over 2 x 10 tests per second.
  EXPECT_NEAR(sc->peer_check->alpha, 1e-3 / (3600.0 * 20.0), 1e-20);
  ASSERT_EQ(sc->peer_check->bound.size(), 5u);
  EXPECT_NEAR(chi2_upper_tail(5, sc->peer_check->bound[4]), sc->peer_check->alpha, 1e-3 * sc->peer_check->alpha);
}

TEST(PeerCheck, ALiarIsExcludedWithin2sAndTheHonestAgentsRecover) {
  for (const char* scheme : {"simple", "cu", "cicu", "pairwise"}) {
    SCOPED_TRACE(scheme);
    const RunResult honest = test::run(scene(scheme, {}));
    const RunResult hurt = test::run(scene(scheme, {"adversary=liar", "adversary_agents=3", "adversary_var_m2=1e-6"}));
    const RunResult defended =
        test::run(scene(scheme, {"adversary=liar", "adversary_agents=3", "adversary_var_m2=1e-6", "peer_check=on"}));
    EXPECT_GT(honest_rmse(hurt, 3), 3 * honest_rmse(honest, 3));  // the attack works without the defence
    EXPECT_LT(honest_rmse(defended, 3), 2 * honest_rmse(honest, 3));
    for (const AgentResult& a : defended.per_agent) {
      if (a.id == 3) continue;
      ASSERT_FALSE(a.blocked_peers.empty()) << "agent " << a.id;
      EXPECT_EQ(a.blocked_peers[0].peer, 3) << "agent " << a.id;
      EXPECT_LE(a.blocked_peers[0].at_s, 2.0) << "agent " << a.id;
      // Readmitted only where the geometry hides the lie (offset across the line of sight), so at most
      // a few episodes, every one the liar's: no honest peer excluded.
      for (const AgentResult::BlockedPeer& b : a.blocked_peers) EXPECT_EQ(b.peer, 3) << "agent " << a.id;
      EXPECT_GT(a.twr_excluded, 0);
    }
    // The liar's ranges that honest agents fused, counted: many without the defence.
    int64_t fused_hurt = 0, fused_defended = 0;
    for (const AgentResult& a : hurt.per_agent) fused_hurt += a.id == 3 ? 0 : a.twr_fused_adversary;
    for (const AgentResult& a : defended.per_agent) fused_defended += a.id == 3 ? 0 : a.twr_fused_adversary;
    EXPECT_GT(fused_hurt, 50);
    EXPECT_LT(fused_defended, fused_hurt / 10);
  }
}

TEST(PeerCheck, HonestRunsExcludeNobody) {
  for (const char* scheme : {"simple", "cu", "cicu", "pairwise", "central"})
    for (uint64_t seed : {1, 2, 3}) {
      const RunResult r = test::run(scene(scheme, {"peer_check=on", "seed=" + std::to_string(seed)}));
      for (const AgentResult& a : r.per_agent) {
        EXPECT_TRUE(a.blocked_peers.empty()) << scheme << " seed " << seed << " agent " << a.id;
        EXPECT_EQ(a.twr_excluded, 0);
      }
    }
}

TEST(PeerCheck, OffByDefaultAndTheMacChangesNoResult) {
  // peer_check off, the MAC on (defaults) and off: the same bits, as before issue 24.
  for (const char* scheme : {"simple", "cicu", "pairwise"}) {
    const RunResult a = test::run(scene(scheme, {}));
    const RunResult b = test::run(scene(scheme, {"peer_auth=off"}));
    EXPECT_EQ(a.trace_hash, b.trace_hash) << scheme;
    EXPECT_FALSE(a.security);
  }
}

TEST(PeerAuth, ForgedAndReplayedFramesAreAllDroppedAndCounted) {
  for (const char* scheme : {"simple", "cu", "cicu"}) {
    SCOPED_TRACE(scheme);
    const RunResult honest = test::run(scene(scheme, {}));
    for (const char* mode : {"forge", "replay"}) {
      SCOPED_TRACE(mode);
      const std::string adv = std::string("adversary=") + mode;
      const RunResult on = test::run(scene(scheme, {adv, "adversary_agents=3"}));
      const RunResult off = test::run(scene(scheme, {adv, "adversary_agents=3", "peer_auth=off"}));
      int64_t injected = 0, dropped = 0, dropped_off = 0;
      for (const AgentResult& a : on.per_agent) {
        injected += a.frames_injected;
        dropped += std::string(mode) == "forge" ? a.frames_forged_dropped : a.frames_replayed_dropped;
      }
      for (const AgentResult& a : off.per_agent) dropped_off += a.frames_forged_dropped + a.frames_replayed_dropped;
      EXPECT_GT(injected, 50);
      EXPECT_EQ(dropped, injected);             // 100 %
      EXPECT_EQ(on.trace_hash, honest.trace_hash);  // nothing of the attack reached a filter
      EXPECT_EQ(dropped_off, 0);                // without the MAC every frame is fused...
      EXPECT_GT(honest_rmse(off, 3), 1.5 * honest_rmse(honest, 3));  // ...and hurts
    }
  }
}

TEST(PeerAuth, PairwiseFramesForgedOrReplayedAreAllDroppedAndNoneFused) {
  // Pairwise's own v2 frames (src/adversary/bystander.h): Reports into the victims' live exchanges with
  // agent 3, and requests (REQ_A + REQ_B) in its name. With the MAC and counter every injected frame is
  // dropped and counted by its reason, and the run has the attack-free run's bits; without them the same
  // attack reaches the filters.
  const RunResult honest = test::run(scene("pairwise", {}));
  for (const char* mode : {"forge", "replay"}) {
    SCOPED_TRACE(mode);
    const bool forge = std::string(mode) == "forge";
    const std::string adv = std::string("adversary=") + mode;
    const RunResult on = test::run(scene("pairwise", {adv, "adversary_agents=3", "adversary_offset_m=5"}));
    const RunResult off = test::run(scene("pairwise", {adv, "adversary_agents=3", "adversary_offset_m=5", "peer_auth=off"}));
    int64_t injected = 0, dropped = 0, other = 0, dropped_off = 0, injected_off = 0;
    ASSERT_EQ(on.per_agent.size(), honest.per_agent.size());
    for (size_t i = 0; i < on.per_agent.size(); ++i) {
      const AgentResult& a = on.per_agent[i];
      injected += a.frames_injected;
      dropped += forge ? a.frames_forged_dropped : a.frames_replayed_dropped;
      other += forge ? a.frames_replayed_dropped : a.frames_forged_dropped;
      EXPECT_EQ(a.id == 3 ? 0 : 1, a.frames_injected > 0 ? 1 : 0) << "agent " << a.id;  // every victim, never agent 3
      EXPECT_EQ(a.twr_applied, honest.per_agent[i].twr_applied) << "agent " << a.id;    // none of them fused
    }
    for (const AgentResult& a : off.per_agent) {
      dropped_off += a.frames_forged_dropped + a.frames_replayed_dropped;
      injected_off += a.frames_injected;
    }
    // forge: 7 victims x 10 requests/s x 20 s of two frames each, plus its Reports (about 1.4/s per victim).
    if (forge) {
      EXPECT_GT(injected, 2 * 7 * 200 + 150);
    }
    EXPECT_GT(injected, 300);
    EXPECT_EQ(dropped, injected);  // 100 %
    EXPECT_EQ(other, 0);           // each for its own reason
    EXPECT_EQ(on.trace_hash, honest.trace_hash);  // nothing of the attack reached a filter
    EXPECT_GT(injected_off, 300);
    EXPECT_EQ(dropped_off, 0);  // without the MAC nothing is refused...
    EXPECT_NE(off.trace_hash, honest.trace_hash);
    EXPECT_GT(honest_rmse(off, 3), 2 * honest_rmse(honest, 3));  // ...and it hurts
  }
}

TEST(PeerAuth, OpenRefusesABadTagAStaleCounterAndAnotherReply) {
  PeerAuth auth;
  auth.on = true;
  const uint8_t key[16] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  uwb_auth_key_from_bytes(&auth.key, key);
  PeerFrame f;
  ASSERT_TRUE(peer_link_seal(auth, 2, 0, 7, true, {1.5, -2, 0.1, 0.01, 0.2}, 41, 9, f));
  EXPECT_EQ(f.len, UWB_PEER_MSG_BYTES + UWB_AUTH_TRAILER_BYTES);
  PeerRx rx;
  PeerState st{};
  EXPECT_EQ(peer_link_open(auth, f, 2, 8, rx, st), PeerOpen::kForged);  // an answer to another request
  ASSERT_EQ(peer_link_open(auth, f, 2, 9, rx, st), PeerOpen::kOk);
  EXPECT_NEAR(st.x_m, 1.5, 1e-6);
  EXPECT_EQ(peer_link_open(auth, f, 2, 9, rx, st), PeerOpen::kReplayed);  // the same frame again
  PeerFrame h;
  ASSERT_TRUE(peer_link_seal(auth, 2, 0, 8, true, {1.5, -2, 0.1, 0.01, 0.2}, 42, 9, h));
  h.bytes[20] ^= 0x80;
  EXPECT_EQ(peer_link_open(auth, h, 2, 9, rx, st), PeerOpen::kForged);
  // A forger's frame: a well-formed body, a trailer without the key.
  PeerFrame forged;
  ASSERT_TRUE(peer_link_seal(PeerAuth{}, 2, 0, 9, true, {9, 9, 1e-4, 0, 1e-4}, 0, 0, forged));
  Rng rng(1, 2, Purpose::kAdversary);
  peer_link_forge_trailer(auth, forged, rng);
  EXPECT_EQ(peer_link_open(auth, forged, 2, 9, rx, st), PeerOpen::kForged);
  // Without authentication the same forged bytes but the trailer decode as a frame.
  PeerFrame plain;
  ASSERT_TRUE(peer_link_seal(PeerAuth{}, 2, 0, 9, true, {9, 9, 1e-4, 0, 1e-4}, 0, 0, plain));
  EXPECT_EQ(peer_link_open(PeerAuth{}, plain, 2, 0, rx, st), PeerOpen::kOk);
  EXPECT_NEAR(st.x_m, 9.0, 1e-6);
}

TEST(Adversary, EveryEngineGivesTheSameBits) {
  const std::vector<std::vector<std::string>> cases = {
      {"scheme=cicu", "adversary=liar", "adversary_agents=3", "adversary_var_m2=1e-6", "peer_check=on"},
      {"scheme=pairwise", "adversary=liar", "adversary_agents=1,6", "adversary_drift_mps=0.3", "peer_check=on"},
      {"scheme=cu", "adversary=forge", "adversary_agents=3", "peer_auth=off", "peer_check=on"},
      {"scheme=simple", "adversary=replay", "adversary_agents=2", "peer_auth=off"},
      {"scheme=pairwise", "adversary=forge", "adversary_agents=3", "peer_auth=off", "peer_check=on"},
      {"scheme=pairwise", "adversary=replay", "adversary_agents=2", "adversary_delay_s=1", "peer_auth=off"},
      {"scheme=pairwise", "adversary=replay", "adversary_agents=2", "adversary_delay_s=1"},
      {"scheme=cicu", "adversary=jam", "adversary_agents=4"},
      {"scheme=central", "adversary=range_offset", "adversary_agents=4", "adversary_offset_m=0.8", "peer_check=on"},
      {"scheme=cu", "ranging_protocol=broadcast", "adversary=liar", "adversary_agents=3", "peer_check=on"},
      {"scheme=ci", "ranging_protocol=broadcast", "adversary=jam", "adversary_agents=2", "adversary_jam_loss=0.5"},
      {"scheme=simple", "ranging_protocol=broadcast", "adversary=range_offset", "adversary_agents=5", "peer_check=on"},
  };
  for (const auto& c : cases) {
    Params p = scene("cicu", {"duration_s=8"});
    for (const std::string& s : c) apply_override(p, s, "test");
    std::string label;
    for (const std::string& s : c) label += s + " ";
    p.engine = "serial";
    const RunResult serial = test::run(p);
    p.engine = "pool";
    p.threads = 3;
    const RunResult pool = test::run(p);
    p.engine = "threads";
    const RunResult threads = test::run(p);
    EXPECT_EQ(serial.trace_hash, pool.trace_hash) << label;
    EXPECT_EQ(serial.trace_hash, threads.trace_hash) << label;
    ASSERT_EQ(serial.per_agent.size(), threads.per_agent.size());
    for (size_t i = 0; i < serial.per_agent.size(); ++i) {
      EXPECT_EQ(serial.per_agent[i].blocked_peers.size(), pool.per_agent[i].blocked_peers.size()) << label;
      EXPECT_EQ(serial.per_agent[i].twr_excluded, threads.per_agent[i].twr_excluded) << label;
      EXPECT_EQ(serial.per_agent[i].frames_forged_dropped, pool.per_agent[i].frames_forged_dropped) << label;
    }
  }
}

TEST(Adversary, SummaryReportsTheBlockedPeersAndTheDrops) {
  const auto s = test::run_shell("cd /tmp && '" + test::binary() +
                                 "' 8 --quiet --set duration_s=10 --set adversary=liar --set adversary_agents=3"
                                 " --set adversary_var_m2=1e-6 --set peer_check=on --summary /tmp/uwbsim_sec24_summary.json 2>&1");
  ASSERT_EQ(s.status, 0) << s.out;
  const std::string j = test::slurp("/tmp/uwbsim_sec24_summary.json");
  EXPECT_NE(j.find("\"adversary\": \"liar\""), std::string::npos);
  EXPECT_NE(j.find("\"frames_forged_dropped\": 0"), std::string::npos);
  EXPECT_NE(j.find("\"blocked_peers\": [{\"peer\": 3, \"at_s\": "), std::string::npos) << j;
  EXPECT_NE(j.find("\"until_s\": null"), std::string::npos);
  EXPECT_NE(j.find("\"twr_fused_adversary\": "), std::string::npos);
  std::remove("/tmp/uwbsim_sec24_summary.json");
}

}  // namespace
}  // namespace uwbsim
