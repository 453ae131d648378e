// Broadcast swarm ranging (firmware/src/ranging/uwb_swarm_ranging.c): ranges
// from a synthetic exchange with drifting clocks, the rotation's fairness, the
// table's ageing and bound, malformed and attacked frames refused and counted,
// and the tag checked by the caller (uwb_sr_receive_opened) giving the same.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "uwb_dstwr.h"
#include "uwb_swarm_ranging.h"

namespace {

constexpr double kC = 299792458.0;

// A radio with a drifting clock: local ticks = ((1 + e) t + offset) mod 2^40.
struct Node {
  uwb_sr_t sr;
  double drift, offset_s;
  double x, y;
  uint64_t ticks(double t_s) const {
    const double local = ((1.0 + drift) * t_s + offset_s) * UWB_DW_TICKS_PER_S;
    return static_cast<uint64_t>(std::fmod(local, 1099511627776.0)) & UWB_DW_TICKS_MASK;
  }
  uint32_t ms(double t_s) const { return static_cast<uint32_t>(((1.0 + drift) * t_s + offset_s) * 1e3); }
};

uwb_sr_state_t state_of(const Node& n) { return {static_cast<float>(n.x), static_cast<float>(n.y), 0.01f, 0.0f, 0.01f}; }

// Sender s broadcasts at true time t; every other node hears it after the time of flight.
// Returns the ranges produced (receiver, peer, range).
struct Got {
  int rx, peer;
  float range_m, drift_ppm;
};
void broadcast(std::vector<Node>& nodes, int s, double t, std::vector<Got>& got, const std::vector<bool>* hears = nullptr) {
  uint8_t buf[UWB_SR_MAX_FRAME_BYTES];
  Node& tx = nodes[static_cast<size_t>(s)];
  const uwb_sr_state_t me = state_of(tx);
  const int len = uwb_sr_build(&tx.sr, tx.ticks(t), tx.ms(t), &me, buf, sizeof buf);
  ASSERT_GT(len, 0);
  for (size_t r = 0; r < nodes.size(); ++r) {
    if (static_cast<int>(r) == s || (hears && !(*hears)[r])) continue;
    Node& rx = nodes[r];
    const double d = std::hypot(rx.x - tx.x, rx.y - tx.y);
    const double t_rx = t + d / kC;
    uwb_sr_range_t out{};
    const int rc = uwb_sr_receive(&rx.sr, buf, static_cast<size_t>(len), rx.ticks(t_rx), rx.ms(t_rx), &out);
    ASSERT_TRUE(rc >= 0 || rc == UWB_SR_ERR_TABLE_FULL) << rc;
    if (rc == 1) got.push_back({static_cast<int>(r), static_cast<int>(out.peer_id), out.range_m, out.drift_ppm});
  }
}

std::vector<Node> swarm(int n, const uwb_auth_key_t* key, uint16_t period_ms = 50) {
  std::vector<Node> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    Node& x = v[static_cast<size_t>(i)];
    EXPECT_EQ(uwb_sr_init(&x.sr, static_cast<uint16_t>(i), period_ms, static_cast<uint16_t>(4 * period_ms), key), 0);
    x.drift = 20e-6 * std::sin(1.7 * i + 0.3);  // within +-20 ppm, all different
    x.offset_s = 3.1 * i + 17.0;                 // clocks wrap (2^40 ticks = 17.2 s) at different times
    x.x = 2.0 * std::cos(0.9 * i) + 0.5 * i;
    x.y = 3.0 * std::sin(0.7 * i);
  }
  return v;
}

TEST(SwarmRanging, TwoDronesWithDriftingClocksRangeAtBothEnds) {
  uwb_auth_key_t key;
  const uint8_t kb[16] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  uwb_auth_key_from_bytes(&key, kb);
  std::vector<Node> n = swarm(2, &key);
  n[0].drift = 20e-6;
  n[1].drift = -15e-6;
  n[0].offset_s = 17.1;  // A's clock wraps during the run
  n[1].offset_s = 2.0;
  const double d = std::hypot(n[0].x - n[1].x, n[0].y - n[1].y);
  std::vector<Got> got;
  for (int k = 0; k < 40; ++k) {
    broadcast(n, 0, 0.050 * k, got);           // A
    broadcast(n, 1, 0.050 * k + 0.0173, got);  // B, unequal reply delays (17 ms / 33 ms)
  }
  // B ranges from A's second frame on, A from B's second: 39 each.
  int at_a = 0, at_b = 0;
  for (const Got& g : got) {
    EXPECT_NEAR(g.range_m, d, 0.005) << "rx " << g.rx;  // float division: 0.3 mm per tick of 4.7 mm
    const double expect_ppm = g.rx == 1 ? (1 + 20e-6) / (1 - 15e-6) * 1e6 - 1e6 : (1 - 15e-6) / (1 + 20e-6) * 1e6 - 1e6;
    EXPECT_NEAR(g.drift_ppm, expect_ppm, 0.05);
    ++(g.rx == 0 ? at_a : at_b);
  }
  EXPECT_EQ(at_a, 39);
  EXPECT_EQ(at_b, 39);
  // Without the second side the drift would not cancel: single-sided TWR over B's 17 ms reply.
  const double ss_error_m = 0.5 * (20e-6 - (-15e-6)) * 0.0173 * kC;
  EXPECT_GT(ss_error_m, 50.0);
}

// The range's instant is the receiver's own frame (uwb_swarm_ranging.h): two drones flying straight at
// 0.5 m/s apart, estimates equal to their true positions. The range is the distance at B's frame, to the
// DS-TWR's first order; the peer's estimate at that instant is A's, interpolated between its two frames;
// B's own is the one its frame carried; and uwb_sr_anchor_now moves the anchor by B's motion since, so that
// the predicted range at B's position now is the range's. Before this, the range was fused against A's
// latest frame's estimate and B's position now: 14-16 mm off here (0.5 m/s over 33 ms, twice).
TEST(SwarmRanging, RangeComesWithTheEstimatesOfItsInstant) {
  std::vector<Node> n = swarm(2, nullptr);
  auto at = [](double t, double x0, double vx) { return x0 + vx * t; };
  std::vector<Got> got;
  int checked = 0;
  double worst_before = 0;
  for (int k = 0; k < 20; ++k) {
    const double ta = 0.050 * k, tb = ta + 0.0173;  // unequal reply delays: 17.3 / 32.7 ms
    n[0].x = at(ta, 0.0, 0.5), n[0].y = at(ta, 0.0, 0.0);
    n[1].x = at(ta, 4.0, 0.0), n[1].y = at(ta, 0.0, 0.5);  // B where it is at A's frame (for the flight time)
    // A sends; B hears it and ranges (from A's second frame on), with B's last frame at tb - 0.050.
    uint8_t buf[UWB_SR_MAX_FRAME_BYTES];
    const uwb_sr_state_t me_a = state_of(n[0]);
    const int len = uwb_sr_build(&n[0].sr, n[0].ticks(ta), n[0].ms(ta), &me_a, buf, sizeof buf);
    ASSERT_GT(len, 0);
    const double t_rx = ta + std::hypot(n[1].x - n[0].x, n[1].y - n[0].y) / kC;
    uwb_sr_range_t r{};
    const int rc = uwb_sr_receive(&n[1].sr, buf, static_cast<size_t>(len), n[1].ticks(t_rx), n[1].ms(t_rx), &r);
    ASSERT_GE(rc, 0);
    if (rc == 1) {
      const double tr = tb - 0.050;  // B's frame the entry quotes: the range's instant
      const double ax = at(tr, 0.0, 0.5), bx = 4.0, by = at(tr, 0.0, 0.5);
      EXPECT_NEAR(r.range_m, std::hypot(bx - ax, by), 0.005) << k;
      EXPECT_NEAR(r.at_peer_x_m, ax, 1e-4) << k;  // A interpolated to tr (it moves linearly)
      EXPECT_NEAR(r.at_peer_y_m, 0.0, 1e-4) << k;
      EXPECT_NEAR(r.at_self_x_m, bx, 1e-4) << k;
      EXPECT_NEAR(r.at_self_y_m, by, 1e-4) << k;
      EXPECT_NEAR(r.age_s, ta - tr, 1e-5) << k;
      EXPECT_FLOAT_EQ(r.peer.x_m, static_cast<float>(n[0].x));  // what the frame carried, unchanged
      // At B's position now (t_rx) the anchor makes the predicted range the range's distance.
      const double b_now_y = at(t_rx, 0.0, 0.5);
      float anc_x = 0, anc_y = 0;
      uwb_sr_anchor_now(&r, 4.0f, static_cast<float>(b_now_y), &anc_x, &anc_y);
      EXPECT_NEAR(std::hypot(4.0 - anc_x, b_now_y - anc_y), std::hypot(bx - ax, by), 0.005) << k;
      worst_before = std::max(worst_before, std::fabs(std::hypot(4.0 - r.peer.x_m, b_now_y - r.peer.y_m) -
                                                      std::hypot(bx - ax, by)));
      ++checked;
    }
    // B sends at tb.
    n[0].x = at(tb, 0.0, 0.5);
    n[1].y = at(tb, 0.0, 0.5);
    const uwb_sr_state_t me_b = state_of(n[1]);
    const int lb = uwb_sr_build(&n[1].sr, n[1].ticks(tb), n[1].ms(tb), &me_b, buf, sizeof buf);
    ASSERT_GT(lb, 0);
    const double tb_rx = tb + std::hypot(n[1].x - n[0].x, n[1].y - n[0].y) / kC;
    uwb_sr_range_t ra{};
    ASSERT_GE(uwb_sr_receive(&n[0].sr, buf, static_cast<size_t>(lb), n[0].ticks(tb_rx), n[0].ms(tb_rx), &ra), 0);
  }
  EXPECT_GE(checked, 18);
  EXPECT_GT(worst_before, 0.012) << "the latest frame's estimate and the position now: off by the motion";
}

TEST(SwarmRanging, DstwrIsExactForLongPeriodsAndRefusesInconsistentStamps) {
  // 1 s rounds (far beyond uwb_dstwr.h's 33 ms): exact integer evaluation, no overflow.
  const double tof_s = 10.0 / kC, ea = 30e-6, eb = -30e-6;
  auto ta = [&](double t) { return static_cast<uint64_t>((1 + ea) * t * UWB_DW_TICKS_PER_S) & UWB_DW_TICKS_MASK; };
  auto tb = [&](double t) { return static_cast<uint64_t>(((1 + eb) * t + 5.0) * UWB_DW_TICKS_PER_S) & UWB_DW_TICKS_MASK; };
  const double t1 = 0.0, t2 = 0.4, t3 = 0.9;  // A, B, A
  float r = 0, drift = 0;
  ASSERT_EQ(uwb_sr_dstwr(ta(t1), ta(t2 + tof_s), ta(t3), tb(t1 + tof_s), tb(t2), tb(t3 + tof_s), 0.0f, &r, &drift), 0);
  EXPECT_NEAR(r, 10.0, 0.01);
  EXPECT_NEAR(drift, 60.0, 0.1);
  // Rp after Tr (B's frame before A's first): order refused.
  EXPECT_EQ(uwb_sr_dstwr(ta(t1), ta(t2 + tof_s), ta(t3), tb(t2 + 0.1), tb(t2), tb(t3 + tof_s), 0.0f, &r, &drift), -1);
  // Stamps of another pairing: A's interval 0.9 s, B's 0.5 s.
  EXPECT_EQ(uwb_sr_dstwr(ta(t1), ta(t2 + tof_s), ta(t3), tb(t1 + 0.2), tb(t2), tb(t3 + tof_s), 0.0f, &r, &drift), -2);
  // 150 ppm apart: refused as a drift no crystal has.
  const double big = 150e-6;
  auto tc = [&](double t) { return static_cast<uint64_t>((1 + big) * t * UWB_DW_TICKS_PER_S) & UWB_DW_TICKS_MASK; };
  EXPECT_EQ(uwb_sr_dstwr(tc(t1), tc(t2 + tof_s), tc(t3), tb(t1 + tof_s), tb(t2), tb(t3 + tof_s), 0.0f, &r, &drift), -2);
}

TEST(SwarmRanging, SixteenDronesRangeEveryPairAtSlotsOverNeighbours) {
  std::vector<Node> n = swarm(16, nullptr);
  std::vector<Got> got;
  const int rounds = 60;
  for (int k = 0; k < rounds; ++k)
    for (int s = 0; s < 16; ++s) broadcast(n, s, 0.050 * k + 0.003 * s, got);
  std::vector<int> per_pair(16 * 16, 0);
  for (const Got& g : got) {
    const double d = std::hypot(n[static_cast<size_t>(g.rx)].x - n[static_cast<size_t>(g.peer)].x,
                                n[static_cast<size_t>(g.rx)].y - n[static_cast<size_t>(g.peer)].y);
    EXPECT_NEAR(g.range_m, d, 0.005);
    ++per_pair[static_cast<size_t>(g.rx * 16 + g.peer)];
  }
  // 10 slots for 15 neighbours: each ordered pair in 10/15 of the frames (first round gives none).
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j) {
      if (i == j) continue;
      const double share = per_pair[static_cast<size_t>(i * 16 + j)] / static_cast<double>(rounds - 2);
      EXPECT_NEAR(share, 10.0 / 15.0, 0.05) << i << "<-" << j;
    }
}

TEST(SwarmRanging, RotationIsFairWhenNeighboursOutnumberSlots) {
  std::vector<Node> n = swarm(26, nullptr);  // node 0 and 25 neighbours, 10 slots
  std::vector<int> carried(26, 0), last(26, -1), max_gap(26, 0);
  std::vector<Got> got;
  for (int k = 0; k < 250; ++k) {
    for (int s = 1; s < 26; ++s) broadcast(n, s, 0.050 * k + 0.001 * s, got);
    uint8_t buf[UWB_SR_MAX_FRAME_BYTES];
    const uwb_sr_state_t me = state_of(n[0]);
    const double t = 0.050 * k + 0.040;
    const int len = uwb_sr_build(&n[0].sr, n[0].ticks(t), n[0].ms(t), &me, buf, sizeof buf);
    ASSERT_GT(len, 0);
    uwb_sr_frame_t f;
    ASSERT_EQ(uwb_sr_decode(buf, static_cast<size_t>(len), &f), len);
    ASSERT_EQ(f.n_rx, UWB_SR_MAX_SLOTS);
    for (unsigned e = 0; e < f.n_rx; ++e) {
      const int id = f.rx[e].id;
      ++carried[static_cast<size_t>(id)];
      if (last[static_cast<size_t>(id)] >= 0)
        max_gap[static_cast<size_t>(id)] = std::max(max_gap[static_cast<size_t>(id)], k - last[static_cast<size_t>(id)]);
      last[static_cast<size_t>(id)] = k;
    }
  }
  for (int id = 1; id < 26; ++id) {
    EXPECT_NEAR(carried[static_cast<size_t>(id)], 250 * 10 / 25, 1) << id;
    EXPECT_LE(max_gap[static_cast<size_t>(id)], 3) << id;  // ceil(25 / 10)
  }
}

TEST(SwarmRanging, TableAgesSilentNeighboursOut) {
  std::vector<Node> n = swarm(3, nullptr);
  std::vector<Got> got;
  for (int k = 0; k < 5; ++k)
    for (int s = 0; s < 3; ++s) broadcast(n, s, 0.050 * k + 0.01 * s, got);
  EXPECT_EQ(uwb_sr_neighbours(&n[0].sr), 2u);
  // Node 2 falls silent; after age_ms (200 ms) of node 0's time it is gone.
  for (int k = 5; k < 8; ++k)
    for (int s = 0; s < 2; ++s) broadcast(n, s, 0.050 * k + 0.01 * s, got);
  EXPECT_EQ(uwb_sr_neighbours(&n[0].sr), 2u);
  for (int k = 8; k < 12; ++k)
    for (int s = 0; s < 2; ++s) broadcast(n, s, 0.050 * k + 0.01 * s, got);
  EXPECT_EQ(uwb_sr_neighbours(&n[0].sr), 1u);
  EXPECT_EQ(n[0].sr.counts.aged_out, 1u);
}

TEST(SwarmRanging, TableIsBoundedAndCountsTheRefused) {
  const int extra = 8;
  std::vector<Node> n = swarm(static_cast<int>(UWB_SR_MAX_NEIGHBOURS) + 1 + extra, nullptr);
  std::vector<Got> got;
  std::vector<bool> only0(n.size(), false);
  only0[0] = true;
  for (size_t s = 1; s < n.size(); ++s) broadcast(n, static_cast<int>(s), 0.0001 * static_cast<double>(s), got, &only0);
  EXPECT_EQ(uwb_sr_neighbours(&n[0].sr), UWB_SR_MAX_NEIGHBOURS);
  EXPECT_EQ(n[0].sr.counts.err_table_full, static_cast<uint32_t>(extra));
  // The first 32 keep their slots while they are heard; once silent for two periods, newcomers take them.
  for (size_t s = 1; s <= UWB_SR_MAX_NEIGHBOURS; ++s) broadcast(n, static_cast<int>(s), 0.05 + 0.0001 * static_cast<double>(s), got, &only0);
  for (size_t s = UWB_SR_MAX_NEIGHBOURS + 1; s < n.size(); ++s)
    broadcast(n, static_cast<int>(s), 0.06 + 0.0001 * static_cast<double>(s), got, &only0);
  EXPECT_EQ(n[0].sr.counts.err_table_full, static_cast<uint32_t>(2 * extra));
  for (size_t s = UWB_SR_MAX_NEIGHBOURS + 1; s < n.size(); ++s)
    broadcast(n, static_cast<int>(s), 0.2 + 0.0001 * static_cast<double>(s), got, &only0);
  EXPECT_EQ(n[0].sr.counts.err_table_full, static_cast<uint32_t>(2 * extra));
  EXPECT_EQ(uwb_sr_neighbours(&n[0].sr), UWB_SR_MAX_NEIGHBOURS);
}

// A valid frame from node 1 (no auth), to be damaged.
std::vector<uint8_t> frame_of(uwb_sr_t& s1, uwb_sr_state_t st, uint64_t ts = 1000000) {
  std::vector<uint8_t> b(UWB_SR_MAX_FRAME_BYTES);
  const int len = uwb_sr_build(&s1, ts, 0, &st, b.data(), b.size());
  b.resize(static_cast<size_t>(len));
  return b;
}

TEST(SwarmRanging, MalformedFramesAreRefusedWithACountedReason) {
  uwb_sr_t rx, s1;
  ASSERT_EQ(uwb_sr_init(&rx, 0, 50, 200, nullptr), 0);
  ASSERT_EQ(uwb_sr_init(&s1, 1, 50, 200, nullptr), 0);
  const uwb_sr_state_t good{1.0f, 2.0f, 0.1f, 0.0f, 0.1f};
  uwb_sr_range_t out{};
  std::vector<uint8_t> b = frame_of(s1, good);
  ASSERT_EQ(uwb_sr_receive(&rx, b.data(), b.size(), 5, 0, &out), 0);
  EXPECT_EQ(rx.counts.rx_ok, 1u);

  std::vector<uint8_t> x = frame_of(s1, good);
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), 10, 5, 0, &out), UWB_SR_ERR_LENGTH);
  x = frame_of(s1, good);
  x.push_back(0);
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_LENGTH);
  x = frame_of(s1, good);
  x[0] = 0xB1;  // a Poll
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_TYPE);
  x = frame_of(s1, good);
  x[31] = UWB_SR_MAX_SLOTS + 1;
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_FIELD);
  x = frame_of(s1, {NAN, 2.0f, 0.1f, 0.0f, 0.1f});
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_FIELD);
  x = frame_of(s1, {1.0f, 2.0f, 0.1f, 0.5f, 0.1f});  // not positive definite
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_IMPLAUSIBLE);
  x = frame_of(s1, {5000.0f, 2.0f, 0.1f, 0.0f, 0.1f});  // outside the area
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_IMPLAUSIBLE);
  x = frame_of(s1, good);
  x[1] = 0;  // claims the receiver's id
  x[2] = 0;
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_SELF);
  x = frame_of(s1, good);
  x[9] = 0;  // period 0 ms
  x[10] = 0;
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_FIELD);
  // Two entries for one neighbour.
  uwb_sr_frame_t f{};
  f.sender_id = 1;
  f.period_ms = 50;
  f.state = good;
  f.n_rx = 2;
  f.rx[0] = {7, 1, 100};
  f.rx[1] = {7, 2, 200};
  uint8_t buf[UWB_SR_MAX_BODY_BYTES];
  const int len = uwb_sr_encode(&f, buf, sizeof buf);
  ASSERT_GT(len, 0);
  EXPECT_EQ(uwb_sr_receive(&rx, buf, static_cast<size_t>(len), 5, 0, &out), UWB_SR_ERR_FIELD);
  // The same frame twice (no authentication: seq and stamp).
  EXPECT_EQ(uwb_sr_receive(&rx, b.data(), b.size(), 5, 0, &out), UWB_SR_ERR_DUPLICATE);
  EXPECT_EQ(rx.counts.err_length, 2u);
  EXPECT_EQ(rx.counts.err_type, 1u);
  EXPECT_EQ(rx.counts.err_field, 4u);
  EXPECT_EQ(rx.counts.err_implausible, 2u);
  EXPECT_EQ(rx.counts.err_self, 1u);
  EXPECT_EQ(rx.counts.err_duplicate, 1u);
  EXPECT_EQ(rx.counts.rx_ok, 1u);
}

TEST(SwarmRanging, AuthenticatedFramesRefuseForgeriesAndReplays) {
  uwb_auth_key_t key, other;
  const uint8_t kb[16] = {9, 8, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6};
  uint8_t ob[16];
  std::memcpy(ob, kb, 16);
  ob[0] ^= 1;
  uwb_auth_key_from_bytes(&key, kb);
  uwb_auth_key_from_bytes(&other, ob);
  uwb_sr_t rx, s1, liar;
  ASSERT_EQ(uwb_sr_init(&rx, 0, 50, 200, &key), 0);
  ASSERT_EQ(uwb_sr_init(&s1, 1, 50, 200, &key), 0);
  ASSERT_EQ(uwb_sr_init(&liar, 1, 50, 200, &other), 0);
  const uwb_sr_state_t good{1.0f, 2.0f, 0.1f, 0.0f, 0.1f};
  uwb_sr_range_t out{};
  std::vector<uint8_t> b = frame_of(s1, good);
  EXPECT_EQ(b.size(), UWB_SR_HEADER_BYTES + UWB_AUTH_TRAILER_BYTES);
  ASSERT_EQ(uwb_sr_receive(&rx, b.data(), b.size(), 5, 0, &out), 0);
  EXPECT_EQ(uwb_sr_receive(&rx, b.data(), b.size(), 5, 0, &out), UWB_SR_ERR_REPLAYED);
  std::vector<uint8_t> x = frame_of(s1, good, 2000000);
  x[12] ^= 0x04;  // one bit of the estimate
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_FORGED);
  x = frame_of(liar, good, 3000000);  // the wrong key
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 5, 0, &out), UWB_SR_ERR_FORGED);
  x = frame_of(s1, good, 4000000);
  EXPECT_EQ(uwb_sr_receive(&rx, x.data(), x.size(), 6, 1, &out), 0);  // the next real one still opens
  EXPECT_EQ(rx.counts.err_replayed, 1u);
  EXPECT_EQ(rx.counts.err_forged, 2u);
  EXPECT_EQ(rx.counts.rx_ok, 2u);
}

TEST(SwarmRanging, AdaptiveBackoffMovesOnlyOffAPredictedOverlap) {
  std::vector<Node> n = swarm(3, nullptr);
  for (Node& x : n) {
    x.drift = 0;
    x.offset_s = 1.0;  // one clock for the arithmetic below
  }
  std::vector<Got> got;
  const double P = 0.050, guard_s = 0.0007;
  const uint64_t guard = static_cast<uint64_t>(guard_s * UWB_DW_TICKS_PER_S);
  // 1 sends 10 ms after 0, 2 sends 0.2 ms after 0: 2's next frame would overlap 0's next.
  for (int k = 0; k < 3; ++k) {
    broadcast(n, 1, P * k + 0.010, got);
    broadcast(n, 2, P * k + 0.0002, got);
    broadcast(n, 0, P * k + P - 0.0001, got);  // 0 last in each period: it has heard both
  }
  const uint64_t last = n[0].ticks(3 * P - 0.0001);
  const uint64_t next = uwb_sr_next_tx(&n[0].sr, last, guard, 0x80000000u);
  const double moved_s = static_cast<double>((next - last) & UWB_DW_TICKS_MASK) / UWB_DW_TICKS_PER_S;
  EXPECT_EQ(n[0].sr.counts.moves, 1u);
  // Predicted arrivals in the window [last + P/2, last + 3P/2): 2 at P + 0.3 ms, 1 at P + 10.1 ms; the
  // largest gap is the window's start to 2's arrival, and the pick lies in its middle half.
  EXPECT_GT(moved_s, P / 2 + (P / 2 + 0.0003) / 4);
  EXPECT_LT(moved_s, P / 2 + 3 * (P / 2 + 0.0003) / 4);
  // Without the conflict (2 silent for long) the period is kept.
  std::vector<Node> m = swarm(2, nullptr);
  for (Node& x : m) {
    x.drift = 0;
    x.offset_s = 1.0;
  }
  for (int k = 0; k < 3; ++k) {
    broadcast(m, 1, P * k + 0.020, got);
    broadcast(m, 0, P * k + P - 0.0001, got);
  }
  const uint64_t l2 = m[0].ticks(3 * P - 0.0001);
  EXPECT_EQ(uwb_sr_next_tx(&m[0].sr, l2, guard, 12345u), (l2 + static_cast<uint64_t>(P * 1000) * static_cast<uint64_t>(UWB_DW_TICKS_PER_S / 1000.0)) & UWB_DW_TICKS_MASK);
  EXPECT_EQ(m[0].sr.counts.moves, 0u);
}

// The silence trigger: our frames reach nobody (as when they collide) while the neighbours talk to each
// other. Two neighbours: each period brings two frames with entries and a free slot that quote none of ours,
// so the period-by-period rule (4 such frames in the period before our last) never fires; the run of such
// frames does, at its fourth. That is the start-up stall of docs/ranging.md (seed 19 at N = 8: 72 % of the
// receptions collided for 3.5 s): few frames decoded in any one period. When one neighbour hears us, its
// frames quote ours and the run starts again: no move. The predicted arrivals alone give no conflict here.
TEST(SwarmRanging, AdaptiveBackoffMovesAfterFourFramesWithRoomThatLeaveUsOut) {
  const double P = 0.050, guard_s = 0.0007;
  const uint64_t guard = static_cast<uint64_t>(guard_s * UWB_DW_TICKS_PER_S);
  const uint64_t tpm = static_cast<uint64_t>(UWB_DW_TICKS_PER_S / 1000.0);
  for (const bool ours_heard : {false, true}) {
    std::vector<Node> n = swarm(3, nullptr);
    for (Node& x : n) {
      x.drift = 0;
      x.offset_s = 1.0;
    }
    std::vector<Got> got;
    const std::vector<bool> to_1{false, true, false};  // 0's frames: heard by 1 only, or by nobody
    const std::vector<bool> to_none{false, false, false};
    const std::vector<bool> to_0_and_1{true, true, false};  // 2's frames: heard by 0 and 1
    for (int k = 0; k < 3; ++k) {
      broadcast(n, 2, P * k + 0.005, got, &to_0_and_1);  // from k = 1 on carries 1's entry
      broadcast(n, 1, P * k + 0.030, got);               // carries 2's entry, and 0's when it heard 0
      broadcast(n, 0, P * k + P - 0.0001, got, ours_heard ? &to_1 : &to_none);
    }
    // 0 heard five frames with entries and room (1's three, 2's last two), two in each of its last periods.
    const uint64_t last = n[0].ticks(3 * P - 0.0001);
    const uint64_t next = uwb_sr_next_tx(&n[0].sr, last, guard, 0x80000000u);
    const uint64_t keep = (last + static_cast<uint64_t>(P * 1000) * tpm) & UWB_DW_TICKS_MASK;
    if (ours_heard) {
      EXPECT_EQ(next, keep);
      EXPECT_EQ(n[0].sr.counts.moves, 0u);
    } else {
      EXPECT_NE(next, keep);
      EXPECT_EQ(n[0].sr.counts.moves, 1u);
      // The new phase gathers its own evidence, from our second frame after the move on.
      EXPECT_EQ(n[0].sr.unquoted_with_room, 0u);
      EXPECT_EQ(n[0].sr.room_settle, 2u);
      broadcast(n, 2, 3 * P + 0.005, got, &to_0_and_1);
      broadcast(n, 1, 3 * P + 0.030, got);
      EXPECT_EQ(n[0].sr.unquoted_with_room, 0u);
      broadcast(n, 0, 4 * P - 0.0001, got, &to_none);
      EXPECT_EQ(n[0].sr.room_settle, 1u);
      broadcast(n, 0, 5 * P - 0.0001, got, &to_none);
      broadcast(n, 2, 5 * P + 0.005, got, &to_0_and_1);
      EXPECT_EQ(n[0].sr.room_settle, 0u);
      EXPECT_EQ(n[0].sr.unquoted_with_room, 1u);
    }
  }
}

// Ageing scans the table only when an entry can have gone silent for age_ms (uwb_sr_t.age_left_ms): the
// entries still leave exactly at the first call more than age_ms after their last frame, each by its own
// age, and a clock that goes backwards (a wrapped difference) drops them as the per-call scan did.
TEST(SwarmRanging, AgeingDropsEachNeighbourAtItsOwnAgeWhateverTheCalls) {
  uwb_sr_t rx, s1, s2;
  ASSERT_EQ(uwb_sr_init(&rx, 0, 50, 200, nullptr), 0);
  ASSERT_EQ(uwb_sr_init(&s1, 1, 50, 200, nullptr), 0);
  ASSERT_EQ(uwb_sr_init(&s2, 2, 50, 200, nullptr), 0);
  const uwb_sr_state_t st{1.0f, 2.0f, 0.1f, 0.0f, 0.1f};
  uint8_t buf[UWB_SR_MAX_FRAME_BYTES];
  uwb_sr_range_t out{};
  auto hear = [&](uwb_sr_t& from, uint64_t ts, uint32_t now) {
    std::vector<uint8_t> b = frame_of(from, st, ts);
    EXPECT_GE(uwb_sr_receive(&rx, b.data(), b.size(), ts + 7, now, &out), 0);
  };
  auto build = [&](uint32_t now) { EXPECT_GT(uwb_sr_build(&rx, 5000000u + now, now, &st, buf, sizeof buf), 0); };
  hear(s1, 1000000, 10000);
  hear(s2, 2000000, 10150);
  for (uint32_t now : {10151u, 10160u, 10199u, 10200u}) build(now);
  EXPECT_EQ(uwb_sr_neighbours(&rx), 2u);
  build(10201);  // s1: 201 ms
  EXPECT_EQ(uwb_sr_neighbours(&rx), 1u);
  EXPECT_EQ(rx.counts.aged_out, 1u);
  build(10350);
  EXPECT_EQ(uwb_sr_neighbours(&rx), 1u);
  build(10351);  // s2: 201 ms
  EXPECT_EQ(uwb_sr_neighbours(&rx), 0u);
  EXPECT_EQ(rx.counts.aged_out, 2u);
  // Heard at 20,000, then a call at 19,000: 2^32 - 1,000 ms of silence as uint32_t, dropped.
  hear(s1, 3000000, 20000);
  EXPECT_EQ(uwb_sr_neighbours(&rx), 1u);
  build(19000);
  EXPECT_EQ(uwb_sr_neighbours(&rx), 0u);
  EXPECT_EQ(rx.counts.aged_out, 3u);
}

// A new sender whose first frame is refused as a replay (counter 0 under a valid tag) keeps its slot with
// nb_heard_ms = 0, so the next call finds it silent since 0 ms and drops it, as the per-call scan did.
TEST(SwarmRanging, NewNeighbourRefusedAsReplayedAgesOutAtTheNextCall) {
  uwb_auth_key_t key;
  const uint8_t kb[16] = {3, 1, 4, 1, 5, 9, 2, 6, 5, 3, 5, 8, 9, 7, 9, 3};
  uwb_auth_key_from_bytes(&key, kb);
  uwb_sr_t rx, s1;
  ASSERT_EQ(uwb_sr_init(&rx, 0, 50, 200, &key), 0);
  ASSERT_EQ(uwb_sr_init(&s1, 1, 50, 200, &key), 0);
  const uwb_sr_state_t st{1.0f, 2.0f, 0.1f, 0.0f, 0.1f};
  std::vector<uint8_t> b = frame_of(s1, st);
  const size_t body = b.size() - UWB_AUTH_TRAILER_BYTES;
  // Counter 0 and its tag, SipHash(key, ctr || reply_to || body) (uwb_auth.h).
  const uint8_t pre[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  uwb_siphash_t h;
  uwb_siphash_init(&h, &key);
  uwb_siphash_update(&h, pre, sizeof pre);
  uwb_siphash_update(&h, b.data(), body);
  const uint64_t tag = uwb_siphash_final(&h);
  for (unsigned i = 0; i < UWB_AUTH_CTR_BYTES; ++i) b[body + i] = 0;
  for (unsigned i = 0; i < UWB_AUTH_TAG_BYTES; ++i) b[body + UWB_AUTH_CTR_BYTES + i] = static_cast<uint8_t>(tag >> (8 * i));
  uwb_sr_range_t out{};
  EXPECT_EQ(uwb_sr_receive(&rx, b.data(), b.size(), 5, 1000, &out), UWB_SR_ERR_REPLAYED);
  EXPECT_EQ(uwb_sr_neighbours(&rx), 1u);
  uint8_t buf[UWB_SR_MAX_FRAME_BYTES];
  ASSERT_GT(uwb_sr_build(&rx, 9000000, 1000, &st, buf, sizeof buf), 0);  // same millisecond: 1,000 ms since 0
  EXPECT_EQ(uwb_sr_neighbours(&rx), 0u);
  EXPECT_EQ(rx.counts.aged_out, 1u);
}

// uwb_sr_receive_opened with uwb_auth_open's result (the simulator checks each frame once for all its
// receivers) gives what uwb_sr_receive gives: the same returns, ranges and counters, forgeries and replays too.
TEST(SwarmRanging, ReceiveWithTheTagCheckedBeforeIsReceive) {
  uwb_auth_key_t key;
  const uint8_t kb[16] = {2, 7, 1, 8, 2, 8, 1, 8, 2, 8, 4, 5, 9, 0, 4, 5};
  uwb_auth_key_from_bytes(&key, kb);
  std::vector<Node> n = swarm(4, &key);
  uwb_sr_t a, b;
  ASSERT_EQ(uwb_sr_init(&a, 9, 50, 200, &key), 0);
  ASSERT_EQ(uwb_sr_init(&b, 9, 50, 200, &key), 0);
  const uwb_sr_state_t me{0.5f, 0.5f, 0.01f, 0.0f, 0.01f};
  int ranges = 0, refused = 0;
  for (int k = 0; k < 20; ++k) {
    for (int s = 0; s < 4; ++s) {
      Node& tx = n[static_cast<size_t>(s)];
      const double t = 0.050 * k + 0.009 * s;
      std::vector<uint8_t> f(UWB_SR_MAX_FRAME_BYTES);
      const uwb_sr_state_t st = state_of(tx);
      const int len = uwb_sr_build(&tx.sr, tx.ticks(t), tx.ms(t), &st, f.data(), f.size());
      ASSERT_GT(len, 0);
      f.resize(static_cast<size_t>(len));
      // The other senders hear it too ...
      for (int r = 0; r < 4; ++r) {
        if (r == s) continue;
        uwb_sr_range_t o{};
        (void)uwb_sr_receive(&n[static_cast<size_t>(r)].sr, f.data(), f.size(), n[static_cast<size_t>(r)].ticks(t), n[static_cast<size_t>(r)].ms(t), &o);
      }
      if (k % 7 == 3 && s == 1) f[14] ^= 0x10;  // now and then a forgery ...
      for (int rep = 0; rep < (k % 5 == 2 ? 2 : 1); ++rep) {  // ... or the same frame twice (a replay)
        uwb_sr_opened_t op{};
        op.rc = uwb_auth_open(&key, f.data(), f.size(), 0u, &op.ctr);
        uwb_sr_range_t ra{}, rb{};
        const uint64_t at = n[0].ticks(t + 1e-8);
        const uint32_t now = n[0].ms(t);
        const int rc_a = uwb_sr_receive(&a, f.data(), f.size(), at, now, &ra);
        const int rc_b = uwb_sr_receive_opened(&b, f.data(), f.size(), &op, at, now, &rb);
        ASSERT_EQ(rc_a, rc_b) << k << " " << s;
        ranges += rc_a == 1;
        refused += rc_a < 0;
        if (rc_a == 1) {
          EXPECT_EQ(ra.peer_id, rb.peer_id);
          EXPECT_EQ(ra.range_m, rb.range_m);
        }
      }
    }
    const double t9 = 0.050 * k + 0.040;
    uint8_t mine[UWB_SR_MAX_FRAME_BYTES], twin[UWB_SR_MAX_FRAME_BYTES];
    const int len9 = uwb_sr_build(&a, n[0].ticks(t9), n[0].ms(t9), &me, mine, sizeof mine);
    ASSERT_GT(len9, 0);
    ASSERT_EQ(uwb_sr_build(&b, n[0].ticks(t9), n[0].ms(t9), &me, twin, sizeof twin), len9);
    ASSERT_EQ(std::memcmp(mine, twin, static_cast<size_t>(len9)), 0);  // a and b are one drone twice
    for (Node& x : n) {  // everyone hears drone 9 after the others' frames, so their next ones quote it
      uwb_sr_range_t o{};
      const int rc9 = uwb_sr_receive(&x.sr, mine, static_cast<size_t>(len9), x.ticks(t9 + 1e-8), x.ms(t9), &o);
      ASSERT_GE(rc9, 0);
    }
  }
  EXPECT_GT(ranges, 20);
  EXPECT_GT(refused, 4);
  EXPECT_EQ(std::memcmp(&a.counts, &b.counts, sizeof a.counts), 0);
  EXPECT_GT(a.counts.err_forged, 0u);
  EXPECT_GT(a.counts.err_replayed, 0u);
  // The caller's result is the one used: a genuine frame said to be forged is refused as forged, and its
  // counter is the one given.
  std::vector<uint8_t> f(UWB_SR_MAX_FRAME_BYTES);
  const uwb_sr_state_t st = state_of(n[1]);
  const int len = uwb_sr_build(&n[1].sr, n[1].ticks(1.01), n[1].ms(1.01), &st, f.data(), f.size());
  ASSERT_GT(len, 0);
  uwb_sr_opened_t op{};
  op.rc = uwb_auth_open(&key, f.data(), static_cast<size_t>(len), 0u, &op.ctr);
  ASSERT_GT(op.rc, 0);
  uwb_sr_range_t r{};
  const uwb_sr_opened_t forged{UWB_AUTH_ERR_FORGED, 0u};
  EXPECT_EQ(uwb_sr_receive_opened(&b, f.data(), static_cast<size_t>(len), &forged, n[0].ticks(1.01), n[0].ms(1.01), &r),
            UWB_SR_ERR_FORGED);
  const uwb_sr_opened_t old{op.rc, op.ctr - 1u};  // the counter of its previous frame, which b took: a replay
  EXPECT_EQ(uwb_sr_receive_opened(&b, f.data(), static_cast<size_t>(len), &old, n[0].ticks(1.01), n[0].ms(1.01), &r),
            UWB_SR_ERR_REPLAYED);
  EXPECT_GE(uwb_sr_receive_opened(&b, f.data(), static_cast<size_t>(len), &op, n[0].ticks(1.01), n[0].ms(1.01), &r), 0);
}

// The decoder's duplicate check looks only at ids whose bit (id mod 32) came up before: ids 32 apart are
// two neighbours, a repeated id still refuses the frame.
TEST(SwarmRanging, DecoderRefusesARepeatedIdAndNotIdsThatShareABit) {
  uwb_sr_frame_t f{};
  f.sender_id = 1;
  f.period_ms = 50;
  f.state = {1.0f, 2.0f, 0.1f, 0.0f, 0.1f};
  f.n_rx = 3;
  f.rx[0] = {5, 1, 100};
  f.rx[1] = {37, 2, 200};
  f.rx[2] = {69, 3, 300};
  uint8_t buf[UWB_SR_MAX_BODY_BYTES];
  int len = uwb_sr_encode(&f, buf, sizeof buf);
  ASSERT_GT(len, 0);
  uwb_sr_frame_t g{};
  ASSERT_EQ(uwb_sr_decode(buf, static_cast<size_t>(len), &g), len);
  EXPECT_EQ(g.rx[1].id, 37u);
  EXPECT_EQ(g.rx[2].rx_ts, 300u);
  f.rx[2] = {5, 3, 300};
  len = uwb_sr_encode(&f, buf, sizeof buf);
  EXPECT_EQ(uwb_sr_decode(buf, static_cast<size_t>(len), &g), UWB_SR_ERR_FIELD);
  EXPECT_EQ(g.rx[2].rx_ts, 300u);  // *out untouched on an error
  EXPECT_EQ(g.rx[2].id, 69u);
}

TEST(SwarmRanging, FullFrameFitsTheDw1000Payload) {
  EXPECT_LE(UWB_SR_MAX_FRAME_BYTES, 125u);
  EXPECT_GT(UWB_SR_MAX_FRAME_BYTES + UWB_SR_ENTRY_BYTES, 125u);  // one more slot would not fit
}

}  // namespace

// The fusion cap goes round the neighbours. Eight drones at fixed phases (every neighbour's frame arrives at
// the same offset of every period, as with the adaptive back-off), on a 1 ms tick: the simulator's former
// bucket of 10 a second (refilled by ticks, as it was) takes the first range after each refill, i.e. the same
// neighbour period after period; uwb_sr_fuse shares them.
TEST(SwarmRanging, FusionCapGoesRoundTheNeighbours) {
  std::vector<Node> n = swarm(8, nullptr);
  std::vector<Got> got;
  std::vector<int> fused(8, 0), bucket(8, 0);
  double tokens = 1.0;
  int64_t last_tick = 0;
  const int periods = 200;  // 10 s
  for (int k = 0; k < periods; ++k)
    for (int s = 0; s < 8; ++s) {
      const int64_t tick = 50 * k + 6 * s;  // ms
      const double t = static_cast<double>(tick) * 1e-3;
      got.clear();
      broadcast(n, s, t, got);
      for (const Got& g : got) {
        if (g.rx != 0) continue;
        if (uwb_sr_fuse(&n[0].sr, static_cast<uint16_t>(g.peer), n[0].ms(t), 10.0f)) ++fused[static_cast<size_t>(g.peer)];
        tokens = std::min(1.0, tokens + 10.0 * static_cast<double>(tick - last_tick) * 1e-3);  // the bucket alone
        last_tick = tick;
        if (tokens >= 1.0) {
          tokens -= 1.0;
          ++bucket[static_cast<size_t>(g.peer)];
        }
      }
    }
  int total = 0, lo = 1 << 30, hi = 0, bucket_hi = 0;
  for (int p = 1; p < 8; ++p) {
    total += fused[static_cast<size_t>(p)];
    lo = std::min(lo, fused[static_cast<size_t>(p)]);
    hi = std::max(hi, fused[static_cast<size_t>(p)]);
    bucket_hi = std::max(bucket_hi, bucket[static_cast<size_t>(p)]);
  }
  EXPECT_EQ(fused[0], 0);
  EXPECT_LE(total, 100 + static_cast<int>(UWB_SR_FUSE_BURST)) << "at most 10 a second over 10 s, and a full bucket at the start";
  EXPECT_GE(total, 98) << "a token that comes while no neighbour is due waits in the bucket";
  EXPECT_LE(hi - lo, 2) << "every neighbour gets its share";
  EXPECT_GT(bucket_hi, 90) << "the plain bucket locks onto one neighbour (the fault the rule mends)";
  // rate 0: every range; a peer not in the table: none.
  EXPECT_EQ(uwb_sr_fuse(&n[0].sr, 3, n[0].ms(10.0), 0.0f), 1);
  EXPECT_EQ(uwb_sr_fuse(&n[0].sr, 77, n[0].ms(11.0), 10.0f), 0);
}

// The derived period (docs/ranging.md): N x max(6 air times, the guard), rounded up, 20 ms at least.
TEST(SwarmRanging, DerivedPeriodIsTheChannelLoadRule) {
  const uint32_t air = 314, guard = UWB_SR_TX_LEAD_US + 2 * 314;  // deck B's UWB_BCAST_GUARD_US
  EXPECT_EQ(uwb_sr_period_ms(2, air, guard), 20u);
  EXPECT_EQ(uwb_sr_period_ms(8, air, guard), 20u);   // 15.4 ms: the floor
  EXPECT_EQ(uwb_sr_period_ms(16, air, guard), 31u);  // 30.85
  EXPECT_EQ(uwb_sr_period_ms(32, air, guard), 62u);  // 61.7
  EXPECT_EQ(uwb_sr_period_ms(64, air, guard), 124u);
  EXPECT_EQ(uwb_sr_period_ms(1000, air, guard), UWB_SR_MAX_PERIOD_MS);
  // A slow data rate: the ALOHA term (six air times) exceeds the guard.
  EXPECT_EQ(uwb_sr_period_ms(16, 1200, UWB_SR_TX_LEAD_US + 2400), 116u);  // 16 x 7.2 ms = 115.2
}

// The table's slots against its rule, kept here with the times in the entries (the table keeps them in an
// array of their own): a known sender keeps its slot; a new one takes the first free slot, else the slot
// silent longest if more than two periods, else it is refused; a neighbour silent for age_ms leaves. 80
// senders, some heard every few ms and most rarely, ids 0 and 0xFFFE among them, so that slots are freed,
// taken and refused.
TEST(SwarmRanging, TableSlotsFollowTheRuleWithManySenders) {
  const uint16_t period = 50, age = 200, me = 0x1234;
  uwb_sr_t rx;
  ASSERT_EQ(uwb_sr_init(&rx, me, period, age, nullptr), 0);
  std::vector<uint16_t> ids = {0, 1, 0x7FFF, 0x8000, 0x8001, 0xFFFE, 2, 0x7FFE};
  for (uint16_t k = 0; ids.size() < 80; ++k) ids.push_back(static_cast<uint16_t>(40503u * (k + 1u) % 65533u + 2u));
  std::vector<uwb_sr_t> tx(ids.size());
  for (size_t s = 0; s < ids.size(); ++s) ASSERT_EQ(uwb_sr_init(&tx[s], ids[s], period, age, nullptr), 0);
  uint16_t slot_id[UWB_SR_MAX_NEIGHBOURS];
  uint32_t heard[UWB_SR_MAX_NEIGHBOURS] = {};
  std::fill(std::begin(slot_id), std::end(slot_id), static_cast<uint16_t>(UWB_SR_NO_ID));
  const uwb_sr_state_t st{1.0f, 2.0f, 0.1f, 0.0f, 0.1f};
  uint8_t buf[UWB_SR_MAX_FRAME_BYTES];
  uint32_t rng = 12345u;
  auto next = [&rng]() { return rng = rng * 1664525u + 1013904223u; };
  int refused = 0, evicted = 0, aged = 0;
  uint32_t now = 1000;
  auto age_out = [&]() {
    for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i)
      if (slot_id[i] != UWB_SR_NO_ID && now - heard[i] > age) slot_id[i] = UWB_SR_NO_ID, ++aged;
  };
  for (int step = 0; step < 6000; ++step) {
    now += next() % 3u;
    const uint32_t r = next();
    // Half the frames from 20 senders; for a while only 10 talk, and the others age out.
    const size_t s = step / 1000 == 3 ? (r >> 12) % 10u : (r >> 8) % 2u ? (r >> 12) % 20u : 20u + (r >> 12) % 60u;
    uwb_sr_range_t out{};
    if (step % 37 == 0) {  // our own frame now and then: ageing at a build, too
      ASSERT_GT(uwb_sr_build(&rx, 9000000u + now, now, &st, buf, sizeof buf), 0);
      age_out();
    } else {
      const int len = uwb_sr_build(&tx[s], 1000000u + 1000u * now, now, &st, buf, sizeof buf);
      ASSERT_GT(len, 0);
      const int rc = uwb_sr_receive(&rx, buf, static_cast<size_t>(len), 5000000u + 1000u * now, now, &out);
      age_out();  // the rule: ageing, then the slot
      int pick = -1;
      for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS && pick < 0; ++i)
        if (slot_id[i] == ids[s]) pick = static_cast<int>(i);
      for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS && pick < 0; ++i)
        if (slot_id[i] == UWB_SR_NO_ID) pick = static_cast<int>(i);
      if (pick < 0) {
        uint32_t longest = 2u * period;
        for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i)
          if (now - heard[i] > longest) longest = now - heard[i], pick = static_cast<int>(i);
        evicted += pick >= 0;
      }
      if (pick < 0) {
        EXPECT_EQ(rc, UWB_SR_ERR_TABLE_FULL) << "step " << step;
        ++refused;
      } else {
        EXPECT_GE(rc, 0) << "step " << step;
        slot_id[pick] = ids[s];
        heard[pick] = now;
      }
    }
    for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i) ASSERT_EQ(rx.nb_id[i], slot_id[i]) << "step " << step << " slot " << i;
  }
  EXPECT_GT(refused, 100);
  EXPECT_GT(evicted, 100);
  EXPECT_GT(aged, 20);
  EXPECT_EQ(rx.counts.err_table_full, static_cast<uint32_t>(refused));
}

// uwb_sr_next_tx against its rule computed plainly (two remainders per neighbour, std::sort, the first largest
// gap; the firmware subtracts instead): random full tables whose neighbours announce periods from 7 to 100 ms (several arrivals in a window,
// up to the 32 kept), at random phases, some arrivals equal, with a guard that always finds a conflict.
TEST(SwarmRanging, AdaptiveBackoffTakesTheFirstLargestGapOfAFullTable) {
  const uint64_t tpm = static_cast<uint64_t>(UWB_DW_TICKS_PER_S / 1000.0);
  const uint16_t periods[] = {50, 50, 50, 25, 100, 7, 20, 49};
  uint32_t rng = 777u;
  auto next = [&rng]() { return rng = rng * 1664525u + 1013904223u; };
  int moved = 0, several = 0, capped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const uint16_t own = trial % 3 ? 50 : 20;
    uwb_sr_t rx;
    ASSERT_EQ(uwb_sr_init(&rx, 0, own, 4 * own, nullptr), 0);
    const uwb_sr_state_t st{1.0f, 2.0f, 0.1f, 0.0f, 0.1f};
    uint8_t buf[UWB_SR_MAX_FRAME_BYTES];
    const uint64_t last = (uint64_t{1} << 40) - 3 * own * tpm + next() % 1000u;  // the window wraps the clock
    const unsigned nbs = trial % 5 == 0 ? 5u : UWB_SR_MAX_NEIGHBOURS;
    uint64_t prev_rx = 0;
    for (unsigned s = 0; s < nbs; ++s) {
      uwb_sr_t tx;
      const uint16_t p = periods[(next() >> 8) % 8u];
      ASSERT_EQ(uwb_sr_init(&tx, static_cast<uint16_t>(s + 1), p, 4 * p, nullptr), 0);
      const int len = uwb_sr_build(&tx, 100, 0, &st, buf, sizeof buf);
      ASSERT_GT(len, 0);
      // Heard up to 5 of its periods before our frame (more than 4 from the window's start: no prediction),
      // every fourth at the instant of the one before.
      const uint64_t back = (s % 4 == 3 && s > 0) ? 0 : (next() % (5u * p * 1000u)) * (tpm / 1000u);
      const uint64_t rx_ts = (s % 4 == 3 && s > 0) ? prev_rx : (last - back) & UWB_DW_TICKS_MASK;
      prev_rx = rx_ts;
      uwb_sr_range_t out{};
      ASSERT_GE(uwb_sr_receive(&rx, buf, static_cast<size_t>(len), rx_ts, 10, &out), 0);
    }
    const uint64_t guard = own * tpm / 2u;
    const uint32_t rnd = next();
    // The rule.
    const uint64_t period = own * tpm, proposal = (last + period) & UWB_DW_TICKS_MASK;
    const uint64_t w0 = (proposal - period / 2u) & UWB_DW_TICKS_MASK;
    std::vector<uint64_t> at;
    bool conflict = false;
    for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i) {
      if (rx.nb_id[i] == UWB_SR_NO_ID || !rx.nb[i].have_prev) continue;
      const uint64_t p = rx.nb[i].period_ms * tpm, since = (w0 - rx.nb[i].prev_rx_ts) & UWB_DW_TICKS_MASK;
      if (since > 4u * p) continue;
      int arrivals = 0;
      for (uint64_t off = (p - since % p) % p; off < period && at.size() < UWB_SR_MAX_NEIGHBOURS; off += p) {
        several += ++arrivals == 2;
        at.push_back(off);
        conflict = conflict || (off > period / 2u ? off - period / 2u : period / 2u - off) < guard;
      }
    }
    capped += at.size() == UWB_SR_MAX_NEIGHBOURS;
    std::sort(at.begin(), at.end());
    uint64_t lo = 0, len = period;
    if (!at.empty()) {
      len = at[0];
      for (size_t i = 0; i < at.size(); ++i) {
        const uint64_t hi = i + 1 < at.size() ? at[i + 1] : period;
        if (hi - at[i] > len) lo = at[i], len = hi - at[i];
      }
    }
    const uint64_t pick = lo + len / 4u + static_cast<uint64_t>((static_cast<double>(rnd) / 4294967296.0) * static_cast<double>(len / 2u));
    const uint64_t want = conflict ? (w0 + pick) & UWB_DW_TICKS_MASK : proposal;
    EXPECT_EQ(uwb_sr_next_tx(&rx, last, guard, rnd), want) << "trial " << trial << ", " << at.size() << " arrivals";
    EXPECT_EQ(rx.counts.moves, conflict ? 1u : 0u);
    moved += conflict;
  }
  EXPECT_GT(moved, 250);
  EXPECT_GT(several, 300);  // neighbours with more than one arrival in the window
  EXPECT_GT(capped, 5);  // and windows with more arrivals than the 32 kept
}
