// Issue 23 item 3: 16 firmware instances on the fake air running the broadcast
// swarm-ranging protocol through deck B's code: the deck-B driver itself
// (uwbB.protocol = 1, uwbB.periodMs) as agent 15 and fifteen protocol engines
// (uwb_peer_twr.c, the driver's engine) as agents 0..14, each with its own
// drifting DW1000 clock. Ranges at both ends of every pair at the rate the
// period gives, estimates exchanged (every fused distance carries the
// sender's estimate as its anchor), the fusion cap, and forged and replayed
// frames refused while the swarm keeps ranging.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <deque>
#include <memory>
#include <vector>

#include "deck_b.hpp"
#include "fake_platform.hpp"
#include "raw_radio.hpp"
#include "swarm.hpp"

extern "C" {
#include "fake_kalman.h"
#include "uwb_deck_b.h"
#include "uwb_swarm_ranging.h"
void UWB_DECK_B_EXTI_CALLBACK(void);
}

namespace {

using fake::Air;
using fake::Platform;
using fake::deck_b::Log;
using fake::deck_b::ProvideKey;
using fake::deck_b::RunTaskMs;

constexpr int kEngines = 15;          // agents 0..14; deck B is agent 15
constexpr int kAgents = kEngines + 1;  // 16 firmware instances
constexpr uint16_t kPeriodMs = 50;
constexpr double kRadiusM = 4.0;

using Radio = fake::RawRadio;

class SwarmBroadcast : public ::testing::Test {
 protected:
  void SetUp() override {
    swarm = std::make_unique<fake::Swarm>(kEngines, UWB_SCHEME_CICU, 10.0f, kRadiusM, 7);
    Platform::Get().Reset();
    fake::PersistentClearAll();
    uwbDeckBHostPowerOn();
    Platform::Get().dw1000_cs_pins = {UWB_DECK_B_CS_PIN.id};
    Platform::Get().read_input = [](int pin) {
      return pin == UWB_DECK_B_IRQ_PIN.id && Air::Get().IrqPending(uwbDeckBDevice()) ? 1 : 0;
    };
    swarm->foreign_irq = [this](dwDevice_t *d) {
      if (d == uwbDeckBDevice()) UWB_DECK_B_EXTI_CALLBACK();
      else if (radio && d == &radio->dev) radio->OnIrq();
    };
    for (int i = 0; i < kEngines; i++) {
      fake::SimAgent &a = (*swarm)[i];
      a.cfg.n_agents = kAgents;
      a.cfg.protocol = UWB_PROTOCOL_BROADCAST;
      a.cfg.period_ms = kPeriodMs;
      // crystals within +-20 ppm, clocks anywhere in their 17 s wrap
      Air::Get().Config(&a.dev).clock_ppm = -20.0 + 40.0 * i / (kEngines - 1);
      Air::Get().Config(&a.dev).clock_offset_ticks = (0x123456789ull * static_cast<uint64_t>(i + 1)) & fake::kMask40;
    }
    // Deck B at the origin: its fake Kalman's estimate is what its frames must carry.
    fakeKalman = fake_kalman_state_t{0.05f, -0.02f, 0.5f, 0.04f, 0.01f, 0.09f, 0};
  }
  void TearDown() override {
    swarm.reset();
    radio.reset();
  }
  void Boot() {
    ASSERT_EQ(fake::SetParam("uwbB", "agentId", kEngines), 0);
    ASSERT_EQ(fake::SetParam("uwbB", "nAgents", kAgents), 0);
    ASSERT_EQ(fake::SetParam("uwbB", "protocol", UWB_PROTOCOL_BROADCAST), 0);
    ASSERT_EQ(fake::SetParam("uwbB", "periodMs", kPeriodMs), 0);
    fake::PersistentLoadAtBoot();
    const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
    ASSERT_NE(d, nullptr);
    DeckInfo info{};
    d->init(&info);
    ASSERT_TRUE(d->test());
    ProvideKey(fake::TestSwarmKeyBytes());
    Air::Get().Config(uwbDeckBDevice()).x_m = 0.0;
    Air::Get().Config(uwbDeckBDevice()).y_m = 0.0;
    Air::Get().Config(uwbDeckBDevice()).clock_ppm = 7.5;
    swarm->StartAll();
  }
  // Ranges agent i obtained from agent j so far.
  uint32_t Ranges(int i, int j) const {
    const uwb_peer_twr_t *t = i == kEngines ? uwbDeckBEngine() : &(*swarm)[i].twr;
    return t->peers[j].ranges;
  }
  double X(int i) const { return i == kEngines ? 0.0 : Air::Get().Config(&(*swarm)[i].dev).x_m; }
  double Y(int i) const { return i == kEngines ? 0.0 : Air::Get().Config(&(*swarm)[i].dev).y_m; }
  std::unique_ptr<fake::Swarm> swarm;
  std::unique_ptr<Radio> radio;
};

TEST_F(SwarmBroadcast, SixteenDronesRangeEveryPairAtThePeriodsRate) {
  Boot();
  RunTaskMs(500);  // start-up: every agent's first frames, tables filled
  std::vector<uint32_t> before(kAgents * kAgents);
  for (int i = 0; i < kAgents; i++)
    for (int j = 0; j < kAgents; j++) before[i * kAgents + j] = Ranges(i, j);
  const double window_s = 2.0;
  RunTaskMs(window_s * 1000);
  // 10 RX entries per frame, 15 neighbours: a pair is served in 10/15 of the frames.
  const double ideal_hz = (1000.0 / kPeriodMs) * (10.0 / (kAgents - 1));
  double sum = 0, lo = 1e9;
  for (int i = 0; i < kAgents; i++) {
    for (int j = 0; j < kAgents; j++) {
      if (i == j) continue;
      const double hz = (Ranges(i, j) - before[i * kAgents + j]) / window_s;
      sum += hz;
      lo = std::min(lo, hz);
      EXPECT_GT(hz, 0.5 * ideal_hz) << "agent " << i << " from " << j;
      EXPECT_LE(hz, ideal_hz + 1.0) << "agent " << i << " from " << j;
    }
  }
  const double mean_hz = sum / (kAgents * (kAgents - 1));
  std::printf("pair_range_hz over %d ordered pairs: mean %.2f, lowest %.2f (ideal %.2f)\n", kAgents * (kAgents - 1),
              mean_hz, lo, ideal_hz);
  EXPECT_GT(mean_hz, 0.9 * ideal_hz);
  // Every range right (DS-TWR with +-20 ppm crystals; the fake air has no jitter here).
  for (int i = 0; i < kEngines; i++) {
    const uwb_peer_twr_t &t = (*swarm)[i].twr;
    for (int j = 0; j < kAgents; j++) {
      if (j == i) continue;
      const double d = std::hypot(X(i) - X(j), Y(i) - Y(j));
      EXPECT_NEAR(t.peers[j].range_m, d, 0.03) << i << " from " << j;
    }
    EXPECT_EQ(t.cnt.forged + t.cnt.replayed + t.cnt.implausible + t.cnt.bad_frames, 0u) << i;
    EXPECT_EQ(t.sr->counts.err_table_full, 0u);
    EXPECT_EQ(uwb_sr_neighbours(t.sr), static_cast<unsigned>(kAgents - 1)) << i;
  }
  // Deck B's own view through its log variables.
  EXPECT_EQ(Log("nNeigh"), kAgents - 1);
  for (int j = 0; j < 8; j++) {
    char name[8];
    std::snprintf(name, sizeof name, "rng%d", j);
    EXPECT_NEAR(Log(name), std::hypot(X(j), Y(j)), 0.03) << name;
  }
  EXPECT_EQ(Log("nForged") + Log("nReplay") + Log("nImplaus") + Log("nBadFrm") + Log("nOtherPr"), 0);
  EXPECT_EQ(Log("phase") == UWB_TWR_LISTEN || Log("phase") == UWB_TWR_BCAST_TX, true);
  const uint64_t frames_b = uwbDeckBEngine()->sr->counts.frames_built;
  EXPECT_NEAR(static_cast<double>(frames_b), 2500.0 / kPeriodMs, 3.0) << "one frame per period";
}

TEST_F(SwarmBroadcast, EstimatesExchangedAndFusionCapped) {
  Boot();
  // Each engine's estimate: its true position plus an offset naming it.
  for (int i = 0; i < kEngines; i++) {
    fake::SimAgent &a = (*swarm)[i];
    a.est.x_m = static_cast<float>(X(i) + 0.01 * i);
    a.est.y_m = static_cast<float>(Y(i));
    a.est.pxx_m2 = 0.02f + 0.001f * i;
    a.cfg.rate_hz = 1000.0f;  // no cap on the engines: every range fused, deck B's among them
    a.SetConfig();
  }
  RunTaskMs(3000);
  // Deck B fused at most rateHz (10) a second, each with the sender's estimate as anchor.
  size_t fused = 0;
  std::vector<int> per_peer(kEngines, 0);
  for (const auto &m : Platform::Get().measurements) {
    if (m.type != MeasurementTypeDistance) continue;
    const auto &d = m.data.distance;
    ASSERT_LT(d.anchorId, kEngines);
    per_peer[d.anchorId]++;
    EXPECT_FLOAT_EQ(d.x, (*swarm)[d.anchorId].est.x_m);
    EXPECT_FLOAT_EQ(d.y, (*swarm)[d.anchorId].est.y_m);
    EXPECT_FLOAT_EQ(d.z, fakeKalman.z);
    fused++;
  }
  EXPECT_GE(fused, 25u);
  EXPECT_LE(fused, 31u) << "3 s at 10 fused a second, and the token the bucket starts with";
  // Round the neighbours (uwb_sr_fuse): none fused within 15 / 10 s of its last, so at most 2 in 3 s each,
  // and most of the 15 get some (a plain bucket would lock onto one).
  int peers = 0;
  for (int n : per_peer) {
    EXPECT_LE(n, 2);
    peers += n > 0;
  }
  EXPECT_GE(peers, 12);
  const uwb_peer_twr_t *b = uwbDeckBEngine();
  EXPECT_EQ(b->cnt.exchanges_ok, fused + b->cnt.unfused + b->cnt.scheme_skips);
  EXPECT_GT(Log("nUnfused"), 200);
  // The engines fused deck B's estimate (the fake Kalman's) and covariance.
  for (int i = 0; i < kEngines; i++) {
    int from_b = 0;
    for (const auto &m : (*swarm)[i].fused) {
      if (m.anchorId != kEngines) continue;
      EXPECT_FLOAT_EQ(m.x, fakeKalman.x);
      EXPECT_FLOAT_EQ(m.y, fakeKalman.y);
      from_b++;
    }
    EXPECT_GT(from_b, 20) << i;
    // 1,000 a second: only ranges within the same millisecond beyond the bucket wait
    const uwb_peer_twr_t &t = (*swarm)[i].twr;
    EXPECT_EQ((*swarm)[i].fused.size() + t.cnt.unfused + t.cnt.scheme_skips, t.cnt.exchanges_ok) << i;
    EXPECT_LT(t.cnt.unfused, t.cnt.exchanges_ok / 20u) << i;
  }
}

TEST_F(SwarmBroadcast, ForgedAndReplayedFramesRefused) {
  Boot();
  radio = std::make_unique<Radio>(1.0, 1.0);
  RunTaskMs(600);
  // Capture frames of agent 3, then replay them; forge others.
  std::vector<std::vector<uint8_t>> captured;
  for (const auto &f : radio->heard)
    if (f.size() > 3 && f[0] == UWB_SR_FRAME_TYPE && f[1] == 3) captured.push_back(f);
  ASSERT_GE(captured.size(), 4u);
  const uwb_peer_twr_t *b = uwbDeckBEngine();
  const uint32_t ranges_before = b->cnt.exchanges_ok;
  const uint32_t forged0 = (*swarm)[0].twr.cnt.forged, replay0 = (*swarm)[0].twr.cnt.replayed;
  int64_t at = Air::Get().NowTicks() + fake::UsToTicks(7000);
  int n_replayed = 0, n_forged = 0;
  for (size_t k = 0; k < captured.size() && k < 6; k++) {
    radio->to_send.emplace_back(at, captured[k]);  // replayed as heard
    n_replayed++;
    at += fake::UsToTicks(13000);
    std::vector<uint8_t> f = captured[k];
    f[11] ^= 0x01u;  // the claimed estimate altered: the tag no longer holds
    radio->to_send.emplace_back(at, f);
    n_forged++;
    at += fake::UsToTicks(11000);
    // A frame in agent 4's name sealed with another key.
    uwb_sr_t liar;
    uwb_auth_key_t other;
    const std::vector<uint8_t> kb(16, 0x5A);
    uwb_auth_key_from_bytes(&other, kb.data());
    ASSERT_EQ(uwb_sr_init(&liar, 4, kPeriodMs, 4 * kPeriodMs, &other), 0);
    liar.auth_tx.next = 1000000u + static_cast<uint32_t>(k);
    const uwb_sr_state_t st{1.0f, 1.0f, 0.01f, 0.0f, 0.01f};
    std::vector<uint8_t> lie(UWB_SR_MAX_FRAME_BYTES);
    const int len = uwb_sr_build(&liar, 12345u, 0u, &st, lie.data(), lie.size());
    ASSERT_GT(len, 0);
    lie.resize(static_cast<size_t>(len));
    radio->to_send.emplace_back(at, lie);
    n_forged++;
    at += fake::UsToTicks(9000);
  }
  RunTaskMs(1500);
  EXPECT_EQ(radio->sent, static_cast<uint32_t>(n_replayed + n_forged));
  // Deck B heard every injected frame that did not collide: refused by reason, never a range from them.
  const double forged_b = Log("nForged"), replay_b = Log("nReplay");
  // (an injected frame may collide with the swarm's, or fall in deck B's own transmission)
  EXPECT_GE(forged_b + replay_b, 0.5 * (n_replayed + n_forged)) << "forged " << forged_b << " replayed " << replay_b;
  EXPECT_GE(forged_b, 0.5 * n_forged);
  EXPECT_GE(replay_b, 1.0);
  EXPECT_GT(b->cnt.exchanges_ok, ranges_before + 100) << "the swarm kept ranging";
  EXPECT_GT((*swarm)[0].twr.cnt.forged, forged0);
  EXPECT_GT((*swarm)[0].twr.cnt.replayed, replay0);
  // Nothing of the liar's reached a filter: agent 4's estimate is its own.
  for (const auto &m : Platform::Get().measurements) {
    if (m.type == MeasurementTypeDistance && m.data.distance.anchorId == 4) {
      EXPECT_FLOAT_EQ(m.data.distance.x, (*swarm)[4].est.x_m);
    }
  }
  EXPECT_EQ(Log("nImplaus"), 0);
}

// Scheme 5 (ci) on broadcast: deck B fuses each range as a distance with the split intersection's noise and
// the covariance scale 1/omega (MeasurementTypeDistanceScaled); a neighbour whose estimate is far less sure
// than deck B's own gives no omega that shrinks det P: skipped and counted in nSkip, never fused.
TEST_F(SwarmBroadcast, CiFusesWithACovarianceScaleAndSkipsWhatOmegaRefuses) {
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_CI), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "rateHz", 1000.0f), 0);  // no cap: every range through the scheme step
  fakeKalman = fake_kalman_state_t{0.05f, -0.02f, 0.5f, 0.6f, 0.1f, 0.5f, 0};
  constexpr int kUnsure = 5;  // engines 0..4 claim 2 m^2 per axis
  for (int i = 0; i < kEngines; i++) {
    fake::SimAgent &a = (*swarm)[i];
    a.est.x_m = static_cast<float>(X(i));
    a.est.y_m = static_cast<float>(Y(i));
    a.est.pxx_m2 = a.est.pyy_m2 = i < kUnsure ? 2.0f : 0.02f;
    a.est.pxy_m2 = 0.0f;
  }
  Boot();
  RunTaskMs(2000);
  const uwb_peer_twr_t *b = uwbDeckBEngine();
  ASSERT_EQ(b->phase == UWB_TWR_LISTEN || b->phase == UWB_TWR_BCAST_TX, true) << "ci is allowed on broadcast";
  size_t fused = 0;
  std::vector<int> per_peer(kEngines, 0);
  const double vf = 0.16 * 0.16;
  for (const auto &m : Platform::Get().measurements) {
    ASSERT_NE(m.type, MeasurementTypeDistance) << "ci never hands a plain distance";
    if (m.type != MeasurementTypeDistanceScaled) continue;
    const auto &d = m.data.distanceScaled.distance;
    const float scale = m.data.distanceScaled.covScale;
    ASSERT_LT(d.anchorId, kEngines);
    per_peer[d.anchorId]++;
    EXPECT_GE(d.anchorId, kUnsure) << "no omega for an unsure neighbour";
    EXPECT_TRUE(std::isfinite(d.distance) && std::isfinite(d.stdDev) && std::isfinite(scale));
    EXPECT_NEAR(d.distance, std::hypot(X(d.anchorId) - 0.0, Y(d.anchorId) - 0.0), 0.03);
    EXPECT_FLOAT_EQ(d.x, (*swarm)[d.anchorId].est.x_m);
    // 1 < 1/omega, and R = omega (sigma^2 + S(P_j) / (1 - omega)) with S(P_j) = 0.02 (isotropic)
    ASSERT_GT(scale, 1.0f);
    const double w = 1.0 / scale;
    EXPECT_NEAR(d.stdDev * d.stdDev, w * (vf + 0.02 / (1.0 - w)), 2e-4 * d.stdDev * d.stdDev);
    EXPECT_GT(d.stdDev * d.stdDev, vf) << "never more confident than the fresh noise alone";
    fused++;
  }
  EXPECT_GT(fused, 200u);
  for (int i = kUnsure; i < kEngines; i++) EXPECT_GT(per_peer[i], 10) << i;
  EXPECT_GT(b->cnt.scheme_skips, 100u) << "the unsure neighbours' ranges";
  EXPECT_EQ(static_cast<uint32_t>(Log("nSkip")), b->cnt.scheme_skips);
  EXPECT_EQ(b->cnt.not_finite, 0u);
  EXPECT_EQ(b->cnt.exchanges_ok, fused + b->cnt.unfused + b->cnt.scheme_skips);
}

TEST_F(SwarmBroadcast, PairwiseRefusedOnBroadcastAndTdmaStillDefault) {
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_PAIRWISE), 0);
  Boot();  // protocol 1 with scheme 4: refused, silent
  RunTaskMs(300);
  EXPECT_EQ(uwbDeckBEngine()->phase, UWB_TWR_DISABLED);
  EXPECT_EQ(Log("nTx"), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_MAX + 1), 0);  // no such scheme: refused too
  RunTaskMs(300);
  EXPECT_EQ(uwbDeckBEngine()->phase, UWB_TWR_DISABLED);
  EXPECT_EQ(Log("nTx"), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_SCHEME_CICU), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "periodMs", 4), 0);  // below UWB_SR_MIN_PERIOD_MS
  RunTaskMs(300);
  EXPECT_EQ(uwbDeckBEngine()->phase, UWB_TWR_DISABLED);
  ASSERT_EQ(fake::SetParam("uwbB", "periodMs", kPeriodMs), 0);
  RunTaskMs(500);
  EXPECT_GT(Log("nTx"), 5);
  EXPECT_GT(Log("nOk"), 20);
}

}  // namespace
