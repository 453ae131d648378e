// The peer DS-TWR engine on several fake DW1000s in one fake air: every pair
// ranged for N = 2..8, 400 frames/s budget kept, lost frames, corrupt frames,
// silent agents, clock drift and 40-bit wrap, scheme switch and disable in
// flight, late Finals (slow estimate, bus stall: HPDWARN), tick jitter.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "swarm.hpp"

namespace {

using fake::Air;
using fake::Swarm;

double TrueDistance(Swarm &s, int i, int j) {
  auto &a = Air::Get().Config(&s[i].dev), &b = Air::Get().Config(&s[j].dev);
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

// Ranges responder i measured from initiator j so far.
uint32_t Ranges(Swarm &s, int i, int j) { return s[i].twr.peers[j].ranges; }

TEST(UwbPeerTwr, EveryPairRangedAndBudgetKeptForNTwoToEight) {
  for (int n = 2; n <= 8; n++) {
    Swarm s(n, UWB_SCHEME_CU, 20.0f);
    s.StartAll();
    const double run_ms = 3000;
    s.RunForMs(run_ms);
    const float rate = s[0].twr.sched.rate_hz;
    EXPECT_LE(3.0f * n * rate, 400.0f + 1e-3f);
    const double frames_per_s = Air::Get().TotalFrames() / (run_ms / 1000.0);
    EXPECT_LE(frames_per_s, 400.0) << "n=" << n;
    for (int i = 0; i < n; i++) {
      const double tx_per_s = Air::Get().Stats(&s[i].dev).tx_frames / (run_ms / 1000.0);
      EXPECT_LE(tx_per_s, 400.0 / n + 1.0) << "agent " << i << " n=" << n;
      uint32_t got = 0;
      for (int j = 0; j < n; j++) {
        if (i == j) continue;
        EXPECT_GT(Ranges(s, i, j), 0u) << "pair " << j << "->" << i << " n=" << n;
        EXPECT_NEAR(s[i].twr.peers[j].range_m, TrueDistance(s, i, j), 0.05) << j << "->" << i;
        got += Ranges(s, i, j);
      }
      // one range per round, minus the first listening round
      const double expected = rate * (run_ms / 1000.0 - 1.0 / rate);
      EXPECT_GT(got, 0.9 * expected) << "agent " << i << " n=" << n;
      EXPECT_EQ(s[i].twr.cnt.timeouts, 0u) << "clean air: no lost exchanges, n=" << n;
      EXPECT_EQ(s[i].fused.size(), got);
    }
  }
}

TEST(UwbPeerTwr, LostFramesDoNotStallTheSchedule) {
  Swarm s(4, UWB_SCHEME_SIMPLE, 10.0f, 3.0, 7);
  for (int i = 0; i < 4; i++) Air::Get().Config(&s[i].dev).rx_drop_prob = 0.2;
  s.StartAll();
  s.RunForMs(2000);
  std::map<std::pair<int, int>, uint32_t> mid;
  uint32_t timeouts = 0;
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 4; j++)
      if (i != j) mid[{i, j}] = Ranges(s, i, j);
  s.RunForMs(3000);
  for (int i = 0; i < 4; i++) {
    timeouts += s[i].twr.cnt.timeouts;
    for (int j = 0; j < 4; j++) {
      if (i == j) continue;
      EXPECT_GT(Ranges(s, i, j), (mid[{i, j}])) << "pair " << j << "->" << i << " stalled";
      EXPECT_NEAR(s[i].twr.peers[j].range_m, TrueDistance(s, i, j), 0.05);
    }
  }
  EXPECT_GT(timeouts, 0u);  // the losses were real and recovered from
}

TEST(UwbPeerTwr, CorruptFramesAreRejectedNeverRanged) {
  Swarm s(3, UWB_SCHEME_CU, 10.0f, 4.0, 11);
  for (int i = 0; i < 3; i++) Air::Get().Config(&s[i].dev).rx_corrupt_prob = 0.15;
  s.StartAll();
  s.RunForMs(4000);
  uint32_t bad = 0;
  for (int i = 0; i < 3; i++) {
    // refused by the length/type/sender checks or, past them, by the tag (a flipped sender
    // id below UWB_MAX_AGENTS is caught by the tag)
    bad += s[i].twr.cnt.bad_frames + s[i].twr.cnt.forged + s[i].twr.cnt.unexpected;
    for (const auto &m : s[i].fused) {
      const int j = m.anchorId;
      ASSERT_LT(j, 3);
      EXPECT_NEAR(m.distance, TrueDistance(s, i, j), 0.05);
    }
    for (int j = 0; j < 3; j++)
      if (i != j) {
        EXPECT_GT(Ranges(s, i, j), 0u);
      }
  }
  EXPECT_GT(bad, 0u);
}

// UWB_MAX_AGENTS = 32 on TDMA: the schedule's clamp (400 / (3 x 32) = 4.17 Hz) and every agent ranging.
TEST(UwbPeerTwr, ThirtyTwoAgentsShareTheTdmaSchedule) {
  const int n = 32;
  Swarm s(n, UWB_SCHEME_CU, 10.0f, 6.0, 3);
  s.StartAll();
  s.RunForMs(3000);
  for (int i = 0; i < n; i++) {
    EXPECT_TRUE(s[i].twr.sched_valid) << i;
    EXPECT_NEAR(s[i].twr.sched.rate_hz, 400.0 / (3 * n), 0.01) << i;
    EXPECT_GT(s[i].twr.cnt.exchanges_ok, 5u) << i;  // 3 s of 4.17 Hz after one round of listening
    for (const auto &m : s[i].fused) {
      ASSERT_LT(m.anchorId, n);
      EXPECT_NEAR(m.distance, TrueDistance(s, i, m.anchorId), 0.05);
    }
  }
  uwb_peer_twr_config_t c = s[0].cfg;
  c.n_agents = UWB_MAX_AGENTS + 1;
  EXPECT_FALSE(uwb_peer_twr_set_config(&s[0].twr, &c, Air::Get().NowUs())) << "33 agents refused";
}

TEST(UwbPeerTwr, SilentAgentIsSkippedAndRecoveredWhenBack) {
  const int n = 4;
  Swarm s(n, UWB_SCHEME_CU, 12.0f);
  s.StartAll();
  s.RunForMs(1000);
  Air::Get().Config(&s[2].dev).powered = false;  // agent 2 drops out
  s.RunForMs(1500);
  std::map<std::pair<int, int>, uint32_t> before;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      if (i != j) before[{i, j}] = Ranges(s, i, j);
  const uint32_t polls_before = s[0].twr.cnt.polls_sent;
  s.RunForMs(2000);
  for (int i : {0, 1, 3}) {
    EXPECT_TRUE(uwb_peer_twr_lost_mask(&s[i].twr) & (1u << 2)) << "agent " << i << " should mark 2 lost";
    for (int j : {0, 1, 3}) {
      if (i != j) {
        EXPECT_GT(Ranges(s, i, j), (before[{i, j}] + 5u)) << j << "->" << i << " stalled";
      }
    }
  }
  // the survivors keep their slots busy: about one Poll per round
  const double rounds = 2.0 * s[0].twr.sched.rate_hz;
  EXPECT_GT(s[0].twr.cnt.polls_sent - polls_before, 0.9 * rounds);

  Air::Get().Config(&s[2].dev).powered = true;  // back: resynchronises by listening
  const uint32_t back_before = Ranges(s, 0, 2) + Ranges(s, 2, 0);
  s.RunForMs(3000);
  EXPECT_GT(Ranges(s, 0, 2) + Ranges(s, 2, 0), back_before);
  EXPECT_FALSE(uwb_peer_twr_lost_mask(&s[0].twr) & (1u << 2));
}

TEST(UwbPeerTwr, StaggeredStartsConvergeToOneSlotPhase) {
  const int n = 5;
  Swarm s(n, UWB_SCHEME_SIMPLE, 10.0f, 3.0, 3);
  for (int i = 0; i < n; i++) {
    s[i].Start();
    s.RunForMs(37.0 + 11.0 * i);  // unrelated phases
  }
  s.RunForMs(2000);
  std::map<int, uint32_t> got_before;
  uint32_t rx_failed_before = 0;
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++) got_before[i] += Ranges(s, i, j);
    rx_failed_before += Air::Get().Stats(&s[i].dev).collisions;
  }
  s.RunForMs(2000);
  uint32_t collisions_after = 0;
  for (int i = 0; i < n; i++) {
    uint32_t got = 0;
    for (int j = 0; j < n; j++) got += Ranges(s, i, j);
    EXPECT_GT(got - got_before[i], 0.9 * 2.0 * s[i].twr.sched.rate_hz) << "agent " << i;
    collisions_after += Air::Get().Stats(&s[i].dev).collisions;
  }
  EXPECT_EQ(collisions_after, rx_failed_before) << "no collisions once synchronised";
}

TEST(UwbPeerTwr, ClockDriftAndFortyBitWrap) {
  Swarm s(3, UWB_SCHEME_SIMPLE, 10.0f, 5.0);
  const double ppm[3] = {-20, 0, 18};
  for (int i = 0; i < 3; i++) {
    auto &rc = Air::Get().Config(&s[i].dev);
    rc.clock_ppm = ppm[i];
    // every clock wraps within the first 1.5 s
    rc.clock_offset_ticks = fake::kMask40 - static_cast<uint64_t>((0.3 + 0.5 * i) * 63897.6e6);
  }
  s.StartAll();
  s.RunForMs(3000);
  for (int i = 0; i < 3; i++) {
    EXPECT_EQ(s[i].twr.cnt.twr_errors, 0u);
    for (int j = 0; j < 3; j++) {
      if (i == j) continue;
      EXPECT_GT(Ranges(s, i, j), 5u);
      EXPECT_NEAR(s[i].twr.peers[j].range_m, TrueDistance(s, i, j), 0.05);
    }
  }
}

TEST(UwbPeerTwr, FusedMeasurementFollowsSchemeAndCanBeSwitchedInFlight) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f, 2.0);
  s[1].est.pxx_m2 = 0.09f;  // peer 1 sits at (-2, 0): u = (1, 0) from agent 1 to agent 0
  s.StartAll();
  s.RunForMs(1500);
  ASSERT_FALSE(s[0].fused.empty());
  const auto &cu = s[0].fused.back();
  EXPECT_EQ(cu.anchorId, 1);
  EXPECT_NEAR(cu.stdDev, std::sqrt(0.16f * 0.16f + 0.09f), 1e-4);
  EXPECT_FLOAT_EQ(cu.x, -2.0f);

  s[0].cfg.scheme = UWB_SCHEME_SIMPLE;
  s[0].SetConfig();
  s.RunForMs(500);
  EXPECT_NEAR(s[0].fused.back().stdDev, 0.16f, 1e-6);

  s[0].cfg.scheme = UWB_SCHEME_OFF;  // still ranging, nothing fused
  s[0].SetConfig();
  const size_t fused_before = s[0].fused.size();
  const uint32_t ranges_before = Ranges(s, 0, 1);
  s.RunForMs(800);
  EXPECT_EQ(s[0].fused.size(), fused_before);
  EXPECT_GT(Ranges(s, 0, 1), ranges_before);

  s[0].cfg.scheme = UWB_SCHEME_CICU;
  s[0].SetConfig();
  s.RunForMs(500);
  EXPECT_GT(s[0].fused.size(), fused_before);
}

// Scheme 5 (ci) on TDMA: the distance goes out with the covariance scale 1/omega; the agent whose own
// estimate is far surer than its peer's finds no omega that shrinks det P and skips (counted).
TEST(UwbPeerTwr, CiOnTdmaFusesWithACovarianceScaleOrSkips) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f, 2.0);
  s[0].est.pxx_m2 = s[0].est.pyy_m2 = 0.5f;  // unsure: ranges to the sure peer are worth an inflation
  s[1].est.pxx_m2 = s[1].est.pyy_m2 = 0.01f;
  for (int i = 0; i < 2; i++) s[i].cfg.scheme = UWB_TWR_SCHEME_CI;
  s.StartAll();
  s.RunForMs(2000);
  ASSERT_GT(s[0].fused.size(), 10u);
  ASSERT_EQ(s[0].fused.size(), s[0].fused_cov_scale.size()) << "every ci range carries its scale";
  const double vf = 0.16 * 0.16;
  for (size_t k = 0; k < s[0].fused.size(); k++) {
    const float scale = s[0].fused_cov_scale[k];
    ASSERT_GT(scale, 1.0f);
    const double w = 1.0 / scale;
    const auto &d = s[0].fused[k];
    EXPECT_EQ(d.anchorId, 1);
    EXPECT_NEAR(d.stdDev * d.stdDev, w * (vf + 0.01 / (1.0 - w)), 1e-4);
  }
  EXPECT_TRUE(s[1].fused.empty()) << "no omega shrinks det P of the sure agent";
  EXPECT_GT(s[1].twr.cnt.scheme_skips, 10u);
  EXPECT_EQ(s[1].twr.cnt.not_finite, 0u);
  EXPECT_GT(Ranges(s, 1, 0), 10u) << "skipped, not stopped";
  // An estimator without the covariance-scale hook (an unpatched tree) cannot run ci: refused.
  static const uwb_peer_twr_ops_t no_scale{&fake::SimAgent::GetEstimate, &fake::SimAgent::Enqueue,
                                           &fake::SimAgent::EnqueuePairwise, nullptr, nullptr, nullptr};
  dwDevice_t dev{};
  dwInit(&dev, nullptr);
  uwb_peer_twr_t t{};
  uwb_peer_twr_init(&t, &dev, &no_scale, &s[0], &s[0].cfg, Air::Get().NowUs());
  EXPECT_EQ(t.phase, UWB_TWR_DISABLED);
  EXPECT_FALSE(uwb_peer_twr_set_config(&t, &s[0].cfg, Air::Get().NowUs()));
}

TEST(UwbPeerTwr, DisableInFlightSilencesTheRadioAndReenableResumes) {
  Swarm s(3, UWB_SCHEME_CU, 10.0f);
  s.StartAll();
  s.RunForMs(1000);
  s[1].cfg.enabled = 0;
  s[1].SetConfig();
  const uint32_t tx_before = Air::Get().Stats(&s[1].dev).tx_frames;
  const size_t fused_before = s[1].fused.size();
  s.RunForMs(1500);
  EXPECT_EQ(Air::Get().Stats(&s[1].dev).tx_frames, tx_before);
  EXPECT_EQ(s[1].fused.size(), fused_before);
  EXPECT_EQ(s[1].twr.phase, UWB_TWR_DISABLED);
  const uint32_t r02 = Ranges(s, 0, 2);
  s.RunForMs(1000);
  EXPECT_GT(Ranges(s, 0, 2), r02) << "the others carry on";

  s[1].cfg.enabled = 1;
  s[1].SetConfig();
  s.RunForMs(1500);
  EXPECT_GT(s[1].fused.size(), fused_before);
}

TEST(UwbPeerTwr, InvalidConfigStopsRangingWithoutCrashing) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f);
  s.StartAll();
  s[0].cfg.agent_id = 5;  // >= n_agents
  EXPECT_FALSE(uwb_peer_twr_set_config(&s[0].twr, &s[0].cfg, Air::Get().NowUs()));
  s.RunForMs(500);
  EXPECT_EQ(s[0].twr.phase, UWB_TWR_DISABLED);
  s[0].cfg.agent_id = 0;
  EXPECT_TRUE(uwb_peer_twr_set_config(&s[0].twr, &s[0].cfg, Air::Get().NowUs()));
  s.RunForMs(1000);
  EXPECT_GT(Ranges(s, 1, 0) + Ranges(s, 0, 1), 0u);
}

TEST(UwbPeerTwr, NoEstimateStillRangesButDoesNotFuse) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f);
  s[1].has_estimate = false;  // Finals from 1 carry no position
  s.StartAll();
  s.RunForMs(1500);
  EXPECT_GT(Ranges(s, 0, 1), 0u);
  for (const auto &m : s[0].fused) EXPECT_NE(m.anchorId, 1);
  EXPECT_GT(s[0].twr.cnt.scheme_skips, 0u);
  EXPECT_TRUE(s[1].fused.empty()) << "1 has no estimate of its own: nothing to fuse";
}

// Stands in for deck A's TDoA3 traffic: a radio sending a 30-byte frame
// every period_us on average (default 1.25 ms: 800 frames/s, twice the LPS
// budget), jittered +-50 % so it cannot lock onto the TDMA round.
struct Interferer : fake::Actor {
  dwDevice_t dev{};
  int64_t next = 0;
  uint64_t period_us;
  std::mt19937_64 rng{123};
  explicit Interferer(uint8_t channel, uint64_t period = 1250) : period_us(period) {
    dwInit(&dev, nullptr);
    dwSetChannel(&dev, channel);
    Air::Get().Config(&dev).x_m = 0.5;
    Air::Get().AddActor(this);
  }
  int64_t NextTicks() const override { return next; }
  void Run(int64_t now) override {
    uint8_t frame[30] = {0x42};
    dwNewTransmit(&dev);
    dwSetData(&dev, frame, sizeof frame);
    dwStartTransmit(&dev);
    std::uniform_int_distribution<uint64_t> jitter(period_us / 2, period_us * 3 / 2);
    next = now + fake::UsToTicks(jitter(rng));
  }
};

TEST(UwbPeerTwr, SameChannelTrafficCollidesButNeverCorruptsARange) {
  Swarm s(3, UWB_SCHEME_CU, 10.0f, 3.0, 4);
  Interferer jammer(CHANNEL_5, 5000);  // a foreign 200 frames/s network on deck B's channel
  s.StartAll();
  s.RunForMs(3000);
  uint32_t disturbed = 0;
  for (int i = 0; i < 3; i++) {
    disturbed += Air::Get().Stats(&s[i].dev).collisions + s[i].twr.cnt.bad_frames;
    for (const auto &m : s[i].fused) EXPECT_NEAR(m.distance, TrueDistance(s, i, m.anchorId), 0.05);
    for (int j = 0; j < 3; j++) {
      if (i != j) {
        EXPECT_GT(Ranges(s, i, j), 0u);
      }
    }
  }
  EXPECT_GT(disturbed, 0u) << "the jammer must be noticed, or the test above proves nothing";
}

// Reading the estimate waits for the Kalman mutex; when that outlasts the
// Final's 1.5 ms delay the Final is late. It must be caught just before
// dwStartTransmit, counted as late (not as a timeout), and the radio must
// listen again at once instead of waiting ~17 s for its clock to wrap.
TEST(UwbPeerTwr, LateFinalAfterASlowEstimateIsCountedAndRecoveredAtOnce) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f);
  s[0].estimate_wait_us = UWB_FINAL_DELAY_US + 100;
  s.StartAll();
  s.RunForMs(2000);
  EXPECT_GT(s[0].twr.cnt.late_tx, 5u);
  EXPECT_EQ(s[0].twr.cnt.timeouts, 0u) << "a late Final is not a lost frame";
  EXPECT_FALSE(Air::Get().WaitingForWrap(&s[0].dev));
  EXPECT_EQ(Air::Get().Stats(&s[0].dev).late_tx, 0u) << "never handed to the chip late";
  EXPECT_GT(Ranges(s, 0, 1), 5u) << "agent 0 still ranges as a responder";
}

// The bus can still stall (deck A) between the check and TXSTRT: the chip
// then flags HPDWARN, which must be read after dwStartTransmit.
TEST(UwbPeerTwr, HpdwarnAfterABusStallIsCaughtAfterStartTransmit) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f);
  Air::Get().Config(&s[0].dev).txstrt_stall_us = UWB_FINAL_DELAY_US;
  s.StartAll();
  s.RunForMs(2000);
  EXPECT_GT(Air::Get().Stats(&s[0].dev).late_tx, 5u) << "the stall made the chip late";
  EXPECT_EQ(s[0].twr.cnt.late_tx, Air::Get().Stats(&s[0].dev).late_tx) << "every HPDWARN counted";
  EXPECT_EQ(s[0].twr.cnt.timeouts, 0u);
  EXPECT_FALSE(Air::Get().WaitingForWrap(&s[0].dev)) << "idled at once, not waiting for the wrap";
  EXPECT_GT(Ranges(s, 0, 1), 5u);
}

// The deck task wakes on 1 ms ticks, so Polls leave up to 1 ms after the slot
// start. Listeners must not take that jitter for a phase error: after the
// swarm has converged the phase is (almost) never re-adopted.
TEST(UwbPeerTwr, TickJitterDoesNotMakeListenersReadoptThePhase) {
  const int n = 4;
  Swarm s(n, UWB_SCHEME_SIMPLE, 10.0f, 3.0, 5);
  for (int i = 0; i < n; i++) {
    s[i].Start();
    s.RunForMs(13.0 + 7.0 * i);
  }
  s.RunForMs(2000);
  std::vector<uint32_t> before;
  for (int i = 0; i < n; i++) before.push_back(s[i].twr.cnt.resyncs);
  s.RunForMs(5000);
  for (int i = 0; i < n; i++) {
    const uint32_t polls_heard = 50 * (n - 1);  // 5 s x 10 rounds/s x 3 peers' Polls
    EXPECT_LE(s[i].twr.cnt.resyncs - before[i], 2u) << "agent " << i << " of " << polls_heard << " Polls";
    EXPECT_EQ(s[i].twr.cnt.timeouts, 0u);
  }
}

// Issue 13 item 2, conventions: dwNewReceive / dwNewTransmit already put the chip in TRXOFF, so the
// exchange's critical path issues no dwIdle of its own (each is an SPI write between RX and a
// delayed TX); only a (re)start idles the radio explicitly. d8a3cd0 idled before every frame.
TEST(UwbPeerTwr, NoRedundantIdleOnTheExchangePath) {
  Swarm s(3, UWB_SCHEME_CICU, 10.0f);
  s.StartAll();
  s.RunForMs(3000);
  for (int i = 0; i < 3; i++) {
    uint32_t got = 0;
    for (int j = 0; j < 3; j++)
      if (j != i) got += Ranges(s, i, j);
    ASSERT_GT(got, 20u) << "agent " << i << " ranged";
    EXPECT_LE(Air::Get().Stats(&s[i].dev).explicit_idles, 1u)
        << "agent " << i << ": " << got << " ranges, explicit dwIdle calls beyond the start";
  }
}

TEST(UwbPeerTwr, RateBelowTheMinimumIsRefused) {
  Swarm s(2, UWB_SCHEME_CU, 10.0f);
  s.StartAll();
  s[0].cfg.rate_hz = 1e-9f;  // would overflow the uint32 slot arithmetic
  EXPECT_FALSE(uwb_peer_twr_set_config(&s[0].twr, &s[0].cfg, Air::Get().NowUs()));
  EXPECT_EQ(s[0].twr.phase, UWB_TWR_DISABLED);
  s[0].cfg.rate_hz = UWB_SCHEDULE_MIN_RATE_HZ;
  EXPECT_TRUE(uwb_peer_twr_set_config(&s[0].twr, &s[0].cfg, Air::Get().NowUs()));
}

}  // namespace
