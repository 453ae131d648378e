// The air-time radio (src/radio/airtime/): a frame's duration on air, collisions and half duplex at a
// receiver, and the broadcast protocol running on it end to end (rates, determinism across engines,
// the inputs it refuses).
#include <gtest/gtest.h>

#include "radio/airtime/air_medium.h"
#include "radio/airtime/airtime.h"
#include "test_util.h"
#include "uwbsim/error.h"

namespace uwbsim {
namespace {

TEST(Airtime, FrameDurationFollowsPreambleRateAndLength) {
  // 126 B at 6.8 Mbps with 128 preamble symbols: 136 x 1.01763 + 21 x 1.02564 + (1008 + 192) x 0.12821 us.
  EXPECT_NEAR(airtime::frame_airtime_s(128, 6800, 126) * 1e6, 138.40 + 21.54 + 153.85, 0.1);
  EXPECT_LT(airtime::frame_airtime_s(64, 6800, 126), airtime::frame_airtime_s(128, 6800, 126));
  EXPECT_LT(airtime::frame_airtime_s(128, 6800, 20), airtime::frame_airtime_s(128, 6800, 126));
  EXPECT_GT(airtime::frame_airtime_s(1024, 110, 126), 10e-3);  // the long-range mode: about 11 ms
}

// Three agents at rest; frames put straight into the outboxes.
struct Bench {
  std::shared_ptr<const Scenario> s = test::scenario({"agents=3", "ranging_protocol=broadcast", "peer_auth=off"});
  std::vector<BroadcastNode> nodes = std::vector<BroadcastNode>(3);
  std::vector<AgentResult> counts = std::vector<AgentResult>(3);
  std::vector<airtime::AirPort> ports;
  Bench() {
    for (int i = 0; i < 3; ++i) {
      broadcast_init(*s, i, nodes[static_cast<size_t>(i)]);
      ports.push_back({&nodes[static_cast<size_t>(i)], nullptr, &counts[static_cast<size_t>(i)]});
    }
  }
  // The medium fed (AirMedium::feed) and every agent at rest at x = 3 i m (agent 1 at x1_m), written at
  // every tick of the epoch as the agents do when they step.
  void place(airtime::AirMedium& m, double x1_m = 3.0) {
    m.feed(ports);
    for (int i = 0; i < 3; ++i) {
      const BroadcastNode& nd = nodes[static_cast<size_t>(i)];
      EXPECT_EQ(nd.air_stride, 3u);
      for (size_t t = 0; t < static_cast<size_t>(s->epoch_ticks); ++t)
        nd.air_pos[t * nd.air_stride] = {i == 1 ? x1_m : 3.0 * i, 0.0};
    }
  }
  void send(int who, double start_s) {
    airtime::AirFrame f;
    f.sender = who;
    f.start_s = start_s;
    f.end_s = start_s + s->airtime_s;
    f.tick = static_cast<int64_t>(start_s * s->prefs.sim_hz);
    f.x_m = 3.0 * who;
    f.len = 40;
    nodes[static_cast<size_t>(who)].outbox.push_back(f);
  }
};

TEST(Airtime, OverlappingFramesAreLostAtEveryReceiverThatHearsBoth) {
  Bench b;
  airtime::AirMedium m(*b.s);
  b.place(m);
  b.send(0, 0.0010);
  b.send(1, 0.0010 + 0.5 * b.s->airtime_s);  // overlaps 0's frame
  b.send(2, 0.0050);                          // alone
  m.epoch(0, b.ports);
  m.epoch(1, b.ports);  // epoch 0's frames are decided once epoch 1's are known
  // Agent 2 hears 0 and 1 overlapping: both lost; 0 and 1 are sending while the other's frame arrives.
  EXPECT_EQ(b.counts[2].frames_collided, 2);
  EXPECT_EQ(b.counts[0].frames_half_duplex, 1);
  EXPECT_EQ(b.counts[1].frames_half_duplex, 1);
  // 2's frame reaches both, 2 x twr_latency after its tick.
  ASSERT_EQ(b.nodes[0].inbox.size(), 1u);
  ASSERT_EQ(b.nodes[1].inbox.size(), 1u);
  EXPECT_EQ(b.nodes[0].inbox[0].sender, 2);
  EXPECT_EQ(b.nodes[0].inbox[0].deliver_tick, 5 + 2 * b.s->epoch_ticks);
  EXPECT_NEAR(b.nodes[0].inbox[0].rx_s - 0.0050, 6.0 / 299792458.0, 1e-12);
  EXPECT_TRUE(b.nodes[2].inbox.empty());
  for (const AgentResult& c : b.counts) EXPECT_EQ(c.frames_sent, 1);
}

TEST(Airtime, AFrameAcrossAnEpochBoundaryStillCollides) {
  Bench b;
  airtime::AirMedium m(*b.s);
  b.place(m);
  const double e_s = b.s->epoch_ticks * b.s->dt_s;
  b.send(0, e_s - 0.2 * b.s->airtime_s);  // the last instant of epoch 0
  m.epoch(0, b.ports);
  b.send(1, e_s + 0.00001);  // the first of epoch 1, inside 0's frame
  m.epoch(1, b.ports);
  m.epoch(2, b.ports);
  EXPECT_EQ(b.counts[2].frames_collided, 2);
  EXPECT_TRUE(b.nodes[2].inbox.empty());
}

TEST(Airtime, FedPositionsAreWhatTheMediumReads) {
  // Fed (AirMedium::feed): the medium reads the positions the agents wrote at each tick. Agent 1 at
  // 3 m hears agent 0's frame after 3 m of flight; written 300 m further away, 1 us later.
  auto run = [](double x1_m) {
    Bench b;
    airtime::AirMedium m(*b.s);
    b.place(m, x1_m);
    b.send(0, 0.0010);
    m.epoch(0, b.ports);
    m.epoch(1, b.ports);
    EXPECT_EQ(b.nodes[1].inbox.size(), 1u);
    return b.nodes[1].inbox.empty() ? -1.0 : b.nodes[1].inbox[0].rx_s;
  };
  const double records = 0.0010 + 3.0 / 299792458.0;  // what agent 1 at rest 3 m away must read
  EXPECT_EQ(run(3.0), records);
  EXPECT_NEAR(run(303.0) - records, 300.0 / 299792458.0, 1e-12);
}

TEST(Airtime, BroadcastRangesEveryPairAndIsDeterministicInEveryEngine) {
  auto run = [](const std::string& engine) {
    Params p = test::params({"agents=8", "duration_s=4", "coverage=full", "ranging_protocol=broadcast", "seed=3"});
    apply_override(p, "engine=" + engine, "test");
    return test::run(p);
  };
  const RunResult serial = run("serial"), pool = run("pool"), threads = run("threads");
  EXPECT_EQ(serial.trace_hash, pool.trace_hash);
  EXPECT_EQ(serial.trace_hash, threads.trace_hash);
  // 7 neighbours, 10 slots, the derived 20 ms: 50 Hz per pair when nothing collides; the first periods give none.
  EXPECT_GT(serial.pair_range_hz, 45.0);
  EXPECT_LE(serial.pair_range_hz, 50.0);
  int64_t sent = 0, received = 0, twr = 0;
  for (const AgentResult& a : serial.per_agent) {
    sent += a.frames_sent;
    received += a.frames_received + a.frames_collided + a.frames_half_duplex + a.frames_lost;
    twr += a.twr_applied + a.twr_rejected + a.twr_skipped;
    EXPECT_EQ(a.frames_refused, 0);
  }
  EXPECT_NEAR(static_cast<double>(sent) / (8 * 4.0), 50.0, 0.6);
  // Every frame but the last epochs' reaches a verdict at each of the 7 others.
  EXPECT_GT(received, 7 * sent - 7 * 8 * 2);
  EXPECT_GT(twr, 0);
}

// The start-up stall of docs/ranging.md (seed 19, 8 agents): the frames met in collisions from the start, and
// the back-off's silence trigger asked for 4 decoded frames with entries within one period, which a colliding
// start rarely gives: 1.75 Hz per pair over the first 3 s, 5,388 receptions collided and 2,093 received. Now
// a run of 4 frames with a free slot that leave ours out also moves a frame, over any number of periods.
TEST(Airtime, ACollidingStartDoesNotStallTheSwarm) {
  const RunResult r = test::run(test::params({"agents=8", "duration_s=3", "coverage=full", "ranging_protocol=broadcast", "seed=19"}));
  int64_t collided = 0, received = 0;
  for (const AgentResult& a : r.per_agent) collided += a.frames_collided, received += a.frames_received;
  EXPECT_GT(r.pair_range_hz, 40.0);  // measured 46.7 (seed 1: 48.0)
  EXPECT_LT(collided, received / 10);  // measured 228 collided, 8,099 received
}

TEST(Airtime, RandomBackoffCollidesMoreThanAdaptive) {
  auto collided = [](const std::string& mode) {
    const RunResult r = test::run(test::params({"agents=16", "duration_s=8", "coverage=full", "ranging_protocol=broadcast",
                                                "bcast_backoff=" + mode, "seed=2"}));
    int64_t c = 0;
    for (const AgentResult& a : r.per_agent) c += a.frames_collided;
    return std::make_pair(c, r.pair_range_hz);
  };
  const auto random = collided("random"), adaptive = collided("adaptive");
  EXPECT_GT(random.first, 10 * adaptive.first);  // measured: 5574 vs 112
  EXPECT_GT(adaptive.second, random.second);
}

TEST(Airtime, FusionCapLimitsWhatReachesTheFilterNotWhatTheRadioGives) {
  auto run = [](const std::string& hz) {
    return test::run(test::params({"agents=8", "duration_s=4", "coverage=full", "ranging_protocol=broadcast", "seed=4",
                                   "bcast_fuse_hz=" + hz}));
  };
  const RunResult all = run("0"), capped = run("5");
  EXPECT_EQ(all.pair_range_hz, capped.pair_range_hz);  // the radio does not know what the filter takes
  for (const AgentResult& a : capped.per_agent) {
    const int64_t fused = a.twr_applied + a.twr_rejected + a.twr_skipped;
    EXPECT_LE(fused, 5 * 4 + static_cast<int64_t>(UWB_SR_FUSE_BURST)) << a.id;  // 5 Hz over 4 s and a full bucket (uwb_sr_fuse)
    EXPECT_GE(fused, 5 * 4 - 4) << a.id;
    EXPECT_GE(a.ranges_obtained - (fused + a.ranges_unfused), 0) << a.id;  // a last one may wait for an EKF tick
    EXPECT_LE(a.ranges_obtained - (fused + a.ranges_unfused), 1) << a.id;
  }
  for (const AgentResult& a : all.per_agent) EXPECT_EQ(a.ranges_unfused, 0);
}

// bcast_period_ms = 0 (the default): uwb_sr_period_ms of the swarm with deck B's guard, so that a period the
// simulator runs is one the drone can fly; an explicit period is kept.
TEST(Airtime, PeriodIsDerivedFromTheSwarmSizeUnlessSet) {
  EXPECT_EQ(test::scenario({"agents=8", "ranging_protocol=broadcast"})->bcast_period_ms, 20);
  EXPECT_EQ(test::scenario({"agents=16", "ranging_protocol=broadcast"})->bcast_period_ms, 31);
  EXPECT_EQ(test::scenario({"agents=32", "ranging_protocol=broadcast"})->bcast_period_ms, 62);
  EXPECT_EQ(test::scenario({"agents=64", "ranging_protocol=broadcast"})->bcast_period_ms, 124);
  EXPECT_EQ(test::scenario({"agents=32", "ranging_protocol=broadcast", "bcast_period_ms=50"})->bcast_period_ms, 50);
  EXPECT_NEAR(test::scenario({"agents=8", "ranging_protocol=broadcast"})->bcast_guard_s, 2 * 314e-6, 2e-6);
  EXPECT_THROW(test::scenario({"agents=4", "ranging_protocol=broadcast", "bcast_period_ms=4"}), InputError);
}

TEST(Airtime, RefusesWhatBroadcastCannotCarry) {
  EXPECT_THROW(test::scenario({"agents=4", "ranging_protocol=broadcast", "scheme=pairwise"}), InputError);
  EXPECT_THROW(test::scenario({"agents=4", "ranging_protocol=broadcast", "bcast_jitter_ms=50"}), InputError);  // 20 ms derived
  EXPECT_THROW(test::scenario({"agents=4", "ranging_protocol=broadcast", "bcast_period_ms=30", "bcast_jitter_ms=30"}), InputError);
  EXPECT_THROW(test::scenario({"agents=4", "airtime_data_kbps=1000"}), InputError);
  EXPECT_THROW(test::scenario({"agents=4", "airtime_preamble_symbols=100"}), InputError);
  EXPECT_NO_THROW(test::scenario({"agents=4", "ranging_protocol=broadcast", "scheme=cu"}));
}

// bcast_align (docs/ranging.md, "The range's instant"): the anchors the filter gets move, the radio does not.
// The same bits in every engine, and off is not on (the trial changes what is fused, not what is received).
TEST(Airtime, RangeInstantAlignmentMovesOnlyTheAnchors) {
  auto run = [](const std::string& align, const std::string& engine) {
    Params p = test::params({"agents=16", "duration_s=4", "coverage=limited", "ranging_protocol=broadcast", "seed=5",
                             "scheme=cu", "bcast_align=" + align});
    apply_override(p, "engine=" + engine, "test");
    return test::run(p);
  };
  const RunResult off = run("off", "serial"), on = run("on", "serial"), on_threads = run("on", "threads");
  EXPECT_EQ(on.trace_hash, on_threads.trace_hash);
  EXPECT_NE(on.trace_hash, off.trace_hash);
  EXPECT_EQ(on.pair_range_hz, off.pair_range_hz);
  int64_t rx_on = 0, rx_off = 0, fused_on = 0, fused_off = 0;
  for (const AgentResult& a : on.per_agent) rx_on += a.frames_received, fused_on += a.twr_applied + a.twr_rejected;
  for (const AgentResult& a : off.per_agent) rx_off += a.frames_received, fused_off += a.twr_applied + a.twr_rejected;
  EXPECT_EQ(rx_on, rx_off);
  EXPECT_GT(fused_on, 0);
  EXPECT_EQ(fused_on, fused_off);
}

}  // namespace
}  // namespace uwbsim
