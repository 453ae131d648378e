// The deck-B driver on the platform fakes, each test booting its own deck
// (power-on state, fresh air): pins and interrupt line of the pinout it was
// built for, boot silent until configured and persistent configuration,
// ranging with simulated peers into the estimator queue, params changed in
// flight, RX-failed interrupts, SPI speed, the bounded IRQ loop, the health
// watchdog, the shared SPI bus and a slow estimator mutex.
#include <gtest/gtest.h>

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>

#include "deck_b.hpp"
#include "fake_platform.hpp"
#include "swarm.hpp"

extern "C" {
#include "fake_kalman.h"
#include "uwb_deck_b.h"
void UWB_DECK_B_EXTI_CALLBACK(void);
}

namespace {

using fake::Air;
using fake::Platform;
using fake::deck_b::Log;
using fake::deck_b::ProvideKey;
using fake::deck_b::RunTaskMs;

constexpr int kPeers = 2;  // simulated agents 0, 1; deck B is agent 2

// What each pinout must look like, written from the wiring (not from the header).
struct Wiring {
  int cs, irq;
  uint8_t port, pin_source;
  uint32_t line;
};
Wiring Expected() {
#if UWB_DECK_B_PINOUT == UWB_DECK_B_PINOUT_THESIS
  return {DECK_GPIO_IO4.id, DECK_GPIO_IO2.id, EXTI_PortSourceGPIOB, EXTI_PinSource5, EXTI_Line5};  // IO2 = PB5
#else
  return {DECK_GPIO_IO2.id, DECK_GPIO_IO4.id, EXTI_PortSourceGPIOC, EXTI_PinSource12, EXTI_Line12};  // IO4 = PC12
#endif
}

class DeckB : public ::testing::Test {
 protected:
  void SetUp() override {
    swarm = std::make_unique<fake::Swarm>(kPeers, UWB_SCHEME_CU, 10.0f, 2.5, 5);
    Platform::Get().Reset();
    fake::PersistentClearAll();
    uwbDeckBHostPowerOn();
    Platform::Get().dw1000_cs_pins = {Expected().cs};
    Platform::Get().read_input = [](int pin) {
      return pin == Expected().irq && Air::Get().IrqPending(uwbDeckBDevice()) ? 1 : 0;
    };
    swarm->foreign_irq = [](dwDevice_t *) { UWB_DECK_B_EXTI_CALLBACK(); };
    for (int i = 0; i < kPeers; i++) (*swarm)[i].cfg.n_agents = kPeers + 1;
    fakeKalman = fake_kalman_state_t{0, 0, 0.5f, 0.04f, 0.01f, 0.09f, 0};
  }
  void TearDown() override { swarm.reset(); }

  // Power on: persistent params are loaded before deck init, as upstream does.
  void Boot(bool configure = true) {
    if (configure) {
      ASSERT_EQ(fake::SetParam("uwbB", "agentId", kPeers), 0);
      ASSERT_EQ(fake::SetParam("uwbB", "nAgents", kPeers + 1), 0);
    }
    fake::PersistentLoadAtBoot();
    const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
    ASSERT_NE(d, nullptr);
    DeckInfo info{};
    d->init(&info);
    ASSERT_TRUE(d->test());
#ifdef FAKE_SWARM_AUTH
    if (provision_key) ProvideKey(fake::TestSwarmKeyBytes());
#endif
    Air::Get().Config(uwbDeckBDevice()).x_m = 0.0;  // at the origin, peers on a 2.5 m circle
    Air::Get().Config(uwbDeckBDevice()).y_m = 0.0;
    swarm->StartAll();
  }
  bool provision_key = true;
  // Every distance queued, pairwise halves (anchor relative to the state at
  // apply time on a patched tree) made absolute at the fake Kalman's position.
  static std::vector<distanceMeasurement_t> Distances() {
    std::vector<distanceMeasurement_t> out;
    for (const auto &m : Platform::Get().measurements) {
      if (m.type == MeasurementTypeDistance) out.push_back(m.data.distance);
      if (m.type == MeasurementTypeDistanceRelative) {
        distanceMeasurement_t d = m.data.distance;
        d.x += fakeKalman.x;
        d.y += fakeKalman.y;
        d.z += fakeKalman.z;
        out.push_back(d);
      }
    }
    return out;
  }
  static bool Said(const std::string &what) {
    for (const auto &l : Platform::Get().debug_lines)
      if (l.find(what) != std::string::npos) return true;
    return false;
  }
  std::unique_ptr<fake::Swarm> swarm;
};

TEST_F(DeckB, InitUsesThePinoutsPinsAndInterruptLine) {
  Boot();
  const auto &p = Platform::Get();
  const Wiring w = Expected();
  // Every pin the driver touches is one it claims in usedGpio.
  const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
  const std::map<int, uint32_t> claim_bit = {{DECK_GPIO_IO2.id, DECK_USING_IO_2},
                                             {DECK_GPIO_IO4.id, DECK_USING_IO_4},
                                             {DECK_GPIO_TX2.id, DECK_USING_PA2}};
  for (int pin : p.touched_pins) {
    ASSERT_TRUE(claim_bit.count(pin)) << "pin " << pin << " touched but not one of IO2, IO4, TX2";
    EXPECT_TRUE(d->usedGpio & claim_bit.at(pin)) << "pin " << pin << " touched but not claimed";
  }
  EXPECT_EQ(d->usedGpio, static_cast<uint32_t>(DECK_USING_IO_2 | DECK_USING_IO_4 | DECK_USING_PA2));
  ASSERT_FALSE(p.spi_log.empty());
  for (const auto &t : p.spi_log) EXPECT_EQ(t.cs_pin_id, w.cs);
  EXPECT_EQ(p.spi_errors, 0);
  EXPECT_EQ(p.spi_depth, 0);
  EXPECT_EQ(p.level[w.cs], HIGH) << "CS released";
  EXPECT_EQ(p.mode[w.irq], INPUT_PULLDOWN) << "a broken IRQ wire must read low";
  EXPECT_EQ(p.mode[DECK_GPIO_TX2.id], INPUT) << "reset released, never driven high";
  EXPECT_NE(p.mode[w.irq], OUTPUT) << "never drive the DW1000's IRQ output";
  ASSERT_EQ(p.exti_sources.size(), 1u);
  EXPECT_EQ(p.exti_sources[0].first, w.port);
  EXPECT_EQ(p.exti_sources[0].second, w.pin_source);
  ASSERT_EQ(p.exti_lines.size(), 1u);
  EXPECT_EQ(p.exti_lines[0], w.line);
  ASSERT_EQ(p.tasks.size(), 1u);
  EXPECT_EQ(p.tasks[0].name, "UWBB");
  EXPECT_EQ(uwbDeckBDevice()->channel, CHANNEL_5);
}

// Issue 24: the swarm key comes from the ground tool in an app-channel
// packet; without it deck B is silent; the key is in no parameter and no log
// variable, and the reply carries only its id.
TEST_F(DeckB, SilentWithoutTheSwarmKeyWhichIsNeverReadableBack) {
  provision_key = false;
  Boot();
  RunTaskMs(1500);
  EXPECT_EQ(Air::Get().Stats(uwbDeckBDevice()).tx_frames, 0u) << "no key: nothing sent";
  EXPECT_EQ(Log("health"), UWB_DECK_B_NO_KEY);
  EXPECT_TRUE(Said("no swarm key"));
  EXPECT_EQ(Log("keyId"), 0.0);
  EXPECT_EQ(fake::FindDriver(UWB_DECK_B_NAME)->status(), 0) << "no key is not a hardware fault";
  // a packet of another app, a short key packet, the all-zero key: refused, still silent
  Platform::Get().appchannel_rx.push_back({1, 2, 3});
  Platform::Get().appchannel_rx.push_back({UWB_DECK_B_KEY_PACKET_MAGIC0, UWB_DECK_B_KEY_PACKET_MAGIC1, 1, 5});
  ProvideKey(std::vector<uint8_t>(16, 0));
  RunTaskMs(300);
  ASSERT_EQ(Platform::Get().appchannel_tx.size(), 2u) << "key packets are answered, other apps' not";
  for (const auto &r : Platform::Get().appchannel_tx) EXPECT_EQ(r[2], UWB_DECK_B_KEY_REPLY_BAD);
  EXPECT_EQ(Air::Get().Stats(uwbDeckBDevice()).tx_frames, 0u);
  Platform::Get().appchannel_tx.clear();
  const auto key = fake::TestSwarmKeyBytes();
  ProvideKey(key);
  RunTaskMs(2000);
  ASSERT_EQ(Platform::Get().appchannel_tx.size(), 1u);
  const auto &reply = Platform::Get().appchannel_tx[0];
  ASSERT_EQ(reply.size(), 7u);
  EXPECT_EQ(reply[2], UWB_DECK_B_KEY_REPLY_OK);
  const uwb_auth_key_t k = fake::TestSwarmKey();
  const uint32_t id = uwb_auth_key_id(&k);
  EXPECT_EQ(reply[3] | (reply[4] << 8) | (reply[5] << 16) | (static_cast<uint32_t>(reply[6]) << 24), id);
  EXPECT_EQ(Log("keyId"), static_cast<double>(id));
  EXPECT_EQ(Log("health"), UWB_DECK_B_OK);
  EXPECT_GT(Log("nOk"), 3.0) << "ranging with the swarm once the key is in";
  // never readable back: no parameter or log variable holds it, no console line shows it
  for (const auto &n : fake::ParamNames("uwbB")) EXPECT_EQ(n.find("key"), std::string::npos) << n;
  for (const auto &n : fake::LogNames("uwbB")) EXPECT_TRUE(n == "keyId" || n.find("key") == std::string::npos) << n;
  char hex[8];
  std::snprintf(hex, sizeof hex, "%02x%02x%02x", key[0], key[1], key[2]);
  for (const auto &l : Platform::Get().debug_lines) EXPECT_EQ(l.find(hex), std::string::npos) << l;
  // the frame-counter reservation is in storage, written before use; a reboot starts above it
  ASSERT_EQ(Platform::Get().storage.count(UWB_DECK_B_CTR_KEY), 1u);
  EXPECT_GT(uwbDeckBEngine()->auth.tx.limit, uwbDeckBEngine()->auth.tx.next);
  const uint32_t used = uwbDeckBEngine()->auth.tx.next;
  uwbDeckBHostPowerOn();
  provision_key = true;
  Boot(false);
  EXPECT_GE(uwbDeckBEngine()->auth.tx.next, used) << "a rebooted drone never reuses a counter";
  EXPECT_EQ(Log("keyId"), 0.0) << "the key is gone at power-off until the ground tool sends it again";
}

TEST_F(DeckB, BootsSilentUntilConfiguredAndTheConfigurationPersists) {
  Boot(false);
  RunTaskMs(2000);
  EXPECT_EQ(Air::Get().Stats(uwbDeckBDevice()).tx_frames, 0u) << "an unconfigured drone must not transmit";
  EXPECT_EQ(Log("phase"), UWB_TWR_DISABLED);
  EXPECT_EQ(Log("health"), UWB_DECK_B_UNCONFIGURED);
  EXPECT_TRUE(Said("not configured"));
  EXPECT_EQ(fake::FindDriver(UWB_DECK_B_NAME)->status(), 0) << "unconfigured is not a hardware fault";

  for (const char *n : {"enable", "scheme", "agentId", "nAgents", "rateHz", "sigmaTwr", "antDelay"}) {
    EXPECT_TRUE(fake::IsPersistent("uwbB", n)) << n;
  }
  ASSERT_EQ(fake::SetParam("uwbB", "agentId", kPeers), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "nAgents", kPeers + 1), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "rateHz", 8), 0);
  for (const char *n : {"agentId", "nAgents", "rateHz"}) ASSERT_TRUE(fake::PersistentStore("uwbB", n));
  RunTaskMs(1500);
  EXPECT_GT(Air::Get().Stats(uwbDeckBDevice()).tx_frames, 0u);
  EXPECT_EQ(Log("health"), UWB_DECK_B_OK);

  // Power cycle: the stored values come back before deck init.
  swarm.reset();
  swarm = std::make_unique<fake::Swarm>(kPeers, UWB_SCHEME_CU, 10.0f, 2.5, 6);
  for (int i = 0; i < kPeers; i++) (*swarm)[i].cfg.n_agents = kPeers + 1;
  swarm->foreign_irq = [](dwDevice_t *) { UWB_DECK_B_EXTI_CALLBACK(); };
  uwbDeckBHostPowerOn();
  double id = -1;
  ASSERT_TRUE(fake::GetParam("uwbB", "agentId", &id));
  EXPECT_EQ(id, UWB_DECK_B_UNSET) << "power-on default";
  Boot(false);
  ASSERT_TRUE(fake::GetParam("uwbB", "agentId", &id));
  EXPECT_EQ(id, kPeers);
  Platform::Get().measurements.clear();
  RunTaskMs(2000);
  EXPECT_NEAR(Log("rateHz"), 8.0, 0.1);
  EXPECT_FALSE(Distances().empty());
}

TEST_F(DeckB, RangesPeersAndFeedsTheEstimatorQueue) {
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_SCHEME_CU), 0);
  Boot();
  RunTaskMs(2500);
  const auto d = Distances();
  ASSERT_GT(d.size(), 10u);
  for (const auto &m : d) {
    EXPECT_LT(m.anchorId, kPeers);
    EXPECT_NEAR(m.distance, 2.5f, 0.05f);
    EXPECT_NEAR(m.stdDev, std::sqrt(0.16f * 0.16f + 0.01f), 1e-3f);  // CU with the peers' 0.01 m^2
    EXPECT_FLOAT_EQ(m.z, fakeKalman.z);
  }
  EXPECT_NEAR(Log("rng0"), 2.5, 0.05);
  EXPECT_NEAR(Log("rng1"), 2.5, 0.05);
  EXPECT_GT(Log("nOk"), 10);
  EXPECT_NEAR(Log("rateHz"), 10.0, 0.1);
  EXPECT_EQ(Log("covSrc"), UWB_COV_SRC_FULL);
  EXPECT_NEAR(Log("R0"), 0.16 * 0.16 + 0.01, 1e-4);
  EXPECT_EQ(Log("nTimeout"), 0);
  // the peers range deck B too, with its Finals carrying the Kalman covariance
  EXPECT_GT((*swarm)[0].twr.peers[kPeers].ranges, 5u);
}

TEST_F(DeckB, SchemeChangedInFlight) {
  Boot();
  RunTaskMs(300);
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_SCHEME_SIMPLE), 0);
  RunTaskMs(50);
  Platform::Get().measurements.clear();
  RunTaskMs(1000);
  auto d = Distances();
  ASSERT_FALSE(d.empty());
  for (const auto &m : d) EXPECT_NEAR(m.stdDev, 0.16f, 1e-6f);

  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_SCHEME_OFF), 0);
  RunTaskMs(50);
  Platform::Get().measurements.clear();
  const double ok_before = Log("nOk");
  RunTaskMs(1000);
  EXPECT_TRUE(Distances().empty()) << "scheme off: ranges are logged, not fused";
  EXPECT_GT(Log("nOk"), ok_before);

  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_SCHEME_CICU), 0);
  RunTaskMs(1000);
  EXPECT_FALSE(Distances().empty());
}

// uwbB.scheme 4: the pairwise exchange (Poll+REQ_A, Answer-PW, REQ_B,
// Report) between deck B and two simulated peers; deck B's halves reach the
// estimator queue as distance measurements through the hand-off, and the
// peers commit deck B's exchanges in both roles.
TEST_F(DeckB, PairwiseSchemeRunsThroughTheDriver) {
  for (int i = 0; i < kPeers; i++) (*swarm)[i].cfg.scheme = UWB_TWR_SCHEME_PAIRWISE;
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_PAIRWISE), 0);
  Boot();
  RunTaskMs(3000);
  const auto d = Distances();
  ASSERT_GT(d.size(), 20u);
  for (const auto &m : d) {
    EXPECT_LT(m.anchorId, kPeers);
    EXPECT_TRUE(std::isfinite(m.distance) && std::isfinite(m.stdDev));
    EXPECT_GT(m.stdDev, 0.0f);
    EXPECT_FLOAT_EQ(m.z, fakeKalman.z);
    // upstream's h at the estimate is a unit vector: the anchor sits L + |nu/m| away
    EXPECT_GE(std::hypot(m.x - fakeKalman.x, m.y - fakeKalman.y), UWB_PW_HANDOFF_LEVER_M - 1e-3f);
  }
  EXPECT_EQ(Log("nPwOk"), static_cast<double>(d.size()));
  EXPECT_EQ(Log("nPwLost"), 0);
  EXPECT_EQ(Log("nPwNak"), 0);
  EXPECT_EQ(Log("nTimeout"), 0);
  EXPECT_EQ(Log("nBadFrm"), 0);
  EXPECT_NEAR(Log("rateHz"), 10.0, 0.1);
  for (int i = 0; i < kPeers; i++) {
    const uwb_pw_counters_t &c = (*swarm)[i].pw.agent.count;
    EXPECT_GT(c.committed_as_responder, 5u) << "peer " << i;
    EXPECT_GT(c.committed_as_requester, 5u) << "peer " << i;
    EXPECT_EQ(c.desync, 0u);
    EXPECT_EQ((*swarm)[i].pw.cnt.handoff_fail, 0u);
  }
  // deck B ranged both peers as responder and got Reports back as requester
  EXPECT_GT(uwbDeckBEngine()->pw->agent.count.committed_as_responder, 5u);
  EXPECT_GT(uwbDeckBEngine()->pw->agent.count.committed_as_requester, 5u);
}

// Issue 22: the pairwise Final waits for the Report in hardware. Deck A's LPS
// task (TDoA3: a packet read and its processing, 700 us about every 2.7 ms, same
// priority) and the Flow deck (a motion burst, 400 us every 10 ms) hold the
// bus, so deck B's task often services the Final's TX-done interrupt after the
// peer's Report has begun: restarting the receiver then (dwWaitForResponse
// false, RX re-enabled in software) lost it; with the receiver left on, no
// Report is lost.
TEST_F(DeckB, ReportsSurviveADelayedTaskOnASharedBus) {
  for (int i = 0; i < kPeers; i++) (*swarm)[i].cfg.scheme = UWB_TWR_SCHEME_PAIRWISE;
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_PAIRWISE), 0);
  Boot();
  Platform::Get().bus_wait_runs_peers = true;  // the peers answer while deck B waits
  Platform::Get().bus_busy_until = [](uint64_t now_us) -> uint64_t {
    // periods prime to the 1 ms tick, so the holds fall on every phase of the exchange
    uint64_t until = 0;
    const uint64_t a = now_us / 2737 * 2737, f = now_us / 9973 * 9973 + 1700;
    if (now_us >= a && now_us < a + 700) until = a + 700;                      // deck A
    if (now_us >= f && now_us < f + 400 && f + 400 > until) until = f + 400;  // Flow deck
    return until;
  };
  RunTaskMs(4000);
  EXPECT_GT(Platform::Get().spi_wait_us, 20000u) << "the task really waited for the bus";
  const auto *pw = uwbDeckBEngine()->pw;
  EXPECT_GT(pw->agent.count.committed_as_requester, 10u) << "deck B's own requests completed";
  std::printf("delayed task: waited %llu us for the bus, %u requests committed, %g Reports lost, %g timeouts, %g late\n",
              static_cast<unsigned long long>(Platform::Get().spi_wait_us), pw->agent.count.committed_as_requester,
              Log("nPwLost"), Log("nTimeout"), Log("nLateTx"));
  EXPECT_EQ(Log("nPwLost"), 0) << "no Report lost";
  for (int i = 0; i < kPeers; i++) EXPECT_EQ((*swarm)[i].pw.agent.count.desync, 0u);
}

// Issue 22: a task that cannot be created (no memory) leaves the deck
// uninitialised: never isInit with no task running.
TEST_F(DeckB, TaskCreationFailureLeavesTheDeckUninitialised) {
  ASSERT_EQ(fake::SetParam("uwbB", "agentId", kPeers), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "nAgents", kPeers + 1), 0);
  fake::PersistentLoadAtBoot();
  Platform::Get().fail_task_create = true;
  const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
  ASSERT_NE(d, nullptr);
  DeckInfo info{};
  d->init(&info);
  EXPECT_FALSE(d->test()) << "the deck test must fail";
  EXPECT_FALSE(uwbDeckBIsInit());
  double v = 1;
  ASSERT_TRUE(fake::GetParam("deck", "uwbPeerB", &v));
  EXPECT_EQ(v, 0.0) << "deck.uwbPeerB";
}

// The factors are sized for UWB_PW_MAX_AGENTS: a larger swarm with scheme 4
// is refused (ranging stops with the console message), other schemes (ci too) run;
// a scheme beyond UWB_TWR_SCHEME_MAX is refused.
TEST_F(DeckB, PairwiseRefusedAboveItsSwarmSize) {
  Boot();
  RunTaskMs(100);
  ASSERT_EQ(fake::SetParam("uwbB", "nAgents", UWB_PW_MAX_AGENTS + 1), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_PAIRWISE), 0);
  RunTaskMs(200);
  EXPECT_EQ(Log("phase"), UWB_TWR_DISABLED);
  EXPECT_TRUE(Said("invalid params"));
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_SCHEME_CICU), 0);
  RunTaskMs(100);
  EXPECT_NE(Log("phase"), UWB_TWR_DISABLED);
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_CI), 0);  // ci: no swarm-size limit
  RunTaskMs(100);
  EXPECT_NE(Log("phase"), UWB_TWR_DISABLED);
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_MAX + 1), 0);
  RunTaskMs(100);
  EXPECT_EQ(Log("phase"), UWB_TWR_DISABLED) << "no scheme 6";
}

TEST_F(DeckB, DisabledInFlightThenReenabled) {
  Boot();
  RunTaskMs(300);
  ASSERT_EQ(fake::SetParam("uwbB", "enable", 0), 0);
  RunTaskMs(20);
  const uint32_t tx_before = Air::Get().Stats(uwbDeckBDevice()).tx_frames;
  Platform::Get().measurements.clear();
  RunTaskMs(1500);
  EXPECT_EQ(Air::Get().Stats(uwbDeckBDevice()).tx_frames, tx_before);
  EXPECT_TRUE(Distances().empty());
  EXPECT_EQ(Log("rateHz"), 0.0);
  EXPECT_EQ(Log("phase"), UWB_TWR_DISABLED);
  const uint32_t r = (*swarm)[0].twr.peers[1].ranges;
  RunTaskMs(500);
  EXPECT_GT((*swarm)[0].twr.peers[1].ranges, r) << "the two simulated peers carry on";

  ASSERT_EQ(fake::SetParam("uwbB", "enable", 1), 0);
  RunTaskMs(1500);
  EXPECT_GT(Air::Get().Stats(uwbDeckBDevice()).tx_frames, tx_before);
  EXPECT_FALSE(Distances().empty());
}

TEST_F(DeckB, RateParamClampedToBudgetAndRefusedBelowTheMinimum) {
  Boot();
  ASSERT_EQ(fake::SetParam("uwbB", "rateHz", 100), 0);
  RunTaskMs(50);
  EXPECT_NEAR(Log("rateHz"), 400.0 / (3 * (kPeers + 1)), 0.5);
  ASSERT_EQ(fake::SetParam("uwbB", "rateHz", 1e-6), 0);
  RunTaskMs(200);
  EXPECT_EQ(Log("phase"), UWB_TWR_DISABLED);
  EXPECT_TRUE(Said("invalid params"));
  ASSERT_EQ(fake::SetParam("uwbB", "rateHz", 10), 0);
  RunTaskMs(50);
  EXPECT_NEAR(Log("rateHz"), 10.0, 0.1);
}

TEST_F(DeckB, InvalidParamsStopRangingWithAMessage) {
  Boot();
  ASSERT_EQ(fake::SetParam("uwbB", "agentId", 9), 0);
  RunTaskMs(200);
  EXPECT_EQ(Log("phase"), UWB_TWR_DISABLED);
  EXPECT_TRUE(Said("invalid params"));
  ASSERT_EQ(fake::SetParam("uwbB", "agentId", kPeers), 0);
  RunTaskMs(100);
  EXPECT_NE(Log("phase"), UWB_TWR_DISABLED);
}

TEST_F(DeckB, ParamAndLogNames) {
  Boot();
  const auto params = fake::ParamNames("uwbB");
  for (const char *n : {"enable", "scheme", "agentId", "nAgents", "rateHz", "sigmaTwr", "antDelay"}) {
    EXPECT_NE(std::find(params.begin(), params.end(), n), params.end()) << n;
  }
  const auto deck = fake::ParamNames("deck");
  EXPECT_NE(std::find(deck.begin(), deck.end(), "uwbPeerB"), deck.end());
  EXPECT_EQ(fake::SetParam("deck", "uwbPeerB", 0), -1) << "read-only";
  const auto logs = fake::LogNames("uwbB");
  for (const char *n : {"rng0", "rng7", "R0", "R7", "nOk", "nTimeout", "nBadFrm", "nSkip", "nLateTx", "nResync",
                        "nIrqStuck", "nWdog", "rateHz", "lost", "covSrc", "health", "nPwOk", "nPwLost", "nPwNak"}) {
    EXPECT_NE(std::find(logs.begin(), logs.end(), n), logs.end()) << n;
  }
}

// The boot value of antDelay is upstream's Loco deck delay, written here from
// its definition (locodeck.h: LOCODECK_ANTENNA_OFFSET 154.6 m x 499.2e6 x 128 / c),
// not from our header; d8a3cd0 had 79 ticks (~0.37 m) less.
TEST_F(DeckB, AntennaDelayDefaultIsUpstreamsLocoDeckValue) {
  Boot();
  double ticks = -1;
  ASSERT_TRUE(fake::GetParam("uwbB", "antDelay", &ticks));
  EXPECT_EQ(ticks, std::floor(154.6 * 499.2e6 * 128 / 299792458.0));
  EXPECT_EQ(ticks, 32951.0);
}

// Collisions latch an RX error. With RX-failed masked (libdw1000's default)
// no interrupt comes, the receiver re-enables itself, and the next good
// frame's interrupt finds the error bit first: dwHandleInterrupt drops it.
TEST_F(DeckB, RxFailedInterruptsAreEnabledSoNoGoodFrameIsDropped) {
  Boot();
  EXPECT_TRUE(Air::Get().Mask(uwbDeckBDevice()) & fake::kStRxFail);
  Air::Get().Config(uwbDeckBDevice()).rx_fcs_error_prob = 0.2;  // a noisy channel: FCS errors
  RunTaskMs(4000);
  EXPECT_GT(Air::Get().Stats(uwbDeckBDevice()).rx_failed, 10u) << "the jammer must collide, or this proves nothing";
  EXPECT_GT(Log("nRxFail"), 10);
  EXPECT_EQ(Air::Get().Stats(uwbDeckBDevice()).dropped_by_latched_error, 0u);
  EXPECT_GT(Log("nOk"), 10);
}

TEST_F(DeckB, SpiSpeedFollowsTheLocoDeckKconfigChoice) {
  Boot();
  RunTaskMs(200);
  const auto &log = Platform::Get().spi_log;
  ASSERT_FALSE(log.empty());
#if defined(CONFIG_DECK_LOCO_SPI_SPEED_12MHZ)
  const uint16_t want = SPI_BAUDRATE_12MHZ;
#else
  const uint16_t want = SPI_BAUDRATE_21MHZ;
#endif
  EXPECT_EQ(log.front().prescaler, SPI_BAUDRATE_2MHZ) << "device id read at low speed";
  EXPECT_EQ(log.back().prescaler, want);
  size_t high = 0;
  for (const auto &t : log) high += t.prescaler == want;
  EXPECT_GT(high, log.size() * 9 / 10);
}

TEST_F(DeckB, BrokenOrStuckIrqLineNeverSpinsTheTask) {
  Boot();
  RunTaskMs(300);
  auto &p = Platform::Get();
  // A broken wire: nothing drives the line; the pull-down reads it low.
  p.read_input = [](int pin) { return pin == Expected().irq ? -1 : 0; };
  EXPECT_EQ(digitalRead(UWB_DECK_B_IRQ_PIN), 0);
  // A chip holding IRQ high (for 200 reads, so an unbounded loop ends and
  // fails here instead of hanging): one wake-up services a bounded number of times.
  static int high_reads;
  high_reads = 200;
  p.read_input = [](int pin) { return pin == Expected().irq && high_reads-- > 0 ? 1 : 0; };
  UWB_DECK_B_EXTI_CALLBACK();
  p.digital_reads = 0;
  uwbDeckBTaskStep();
  EXPECT_LE(p.digital_reads, UWB_DECK_B_IRQ_MAX_LOOPS + 1u);
  EXPECT_EQ(Log("nIrqStuck"), 1);
}

// Upstream's Loco deck checks CHAN_CTRL after a quiet spell; so does deck B,
// and it reconfigures the chip when a glitch reset it.
TEST_F(DeckB, HealthWatchdogReconfiguresAChipThatLostItsConfiguration) {
  Boot();
  RunTaskMs(1000);
  ASSERT_EQ(Log("health"), UWB_DECK_B_OK);
  Air::Get().PowerGlitch(uwbDeckBDevice());
  RunTaskMs(100);
  const double ok_after_glitch = Log("nOk");
  RunTaskMs(2500);
  EXPECT_GE(Log("nWdog"), 1);
  EXPECT_EQ(Log("health"), UWB_DECK_B_OK) << "reconfigured";
  EXPECT_GT(Log("nOk"), ok_after_glitch + 5) << "ranging again";

  Air::Get().Config(uwbDeckBDevice()).miso_floating = true;  // SPI gone
  RunTaskMs(1500);
  EXPECT_EQ(Log("health"), UWB_DECK_B_SPI_DEAD);
  EXPECT_NE(fake::FindDriver(UWB_DECK_B_NAME)->status(), 0) << "readable as a deck fault";
}

// Deck A shares the SPI bus and the estimator holds its mutex: deck B's
// transactions wait, Finals that would be late are abandoned and counted,
// and no range is ever wrong.
TEST_F(DeckB, SharedBusAndASlowEstimatorMutex) {
  Boot();
  // deck A: a 196-byte transaction at 21 MHz (~76 us) starting every 500 us
  Platform::Get().bus_busy_until = [](uint64_t now_us) -> uint64_t {
    const uint64_t start = now_us / 500 * 500;
    return now_us < start + 76 ? start + 76 : 0;
  };
  RunTaskMs(2000);
  EXPECT_GT(Platform::Get().spi_wait_us, 1000u) << "the bus contention was real";
  EXPECT_EQ(Log("nTimeout"), 0);
  EXPECT_GT(Log("nOk"), 10);

  fakeKalman.mutex_wait_us = UWB_FINAL_DELAY_US;  // the estimator holds its mutex past the Final's slot
  const double late_before = Log("nLateTx");
  Platform::Get().measurements.clear();
  RunTaskMs(2000);
  EXPECT_GT(Log("nLateTx"), late_before + 5);
  EXPECT_FALSE(Air::Get().WaitingForWrap(uwbDeckBDevice()));
  for (const auto &m : Distances()) EXPECT_NEAR(m.distance, 2.5f, 0.05f);
}

// Upstream's conventions: every parameter and log variable of the driver has
// a /** @brief */ comment, and PARAM_ADD (not PARAM_ADD_CORE) is used.
TEST(DeckBSource, EveryParamAndLogHasADocCommentAndNoCoreParams) {
  std::ifstream f(UWB_DECK_B_SOURCE);
  ASSERT_TRUE(f) << UWB_DECK_B_SOURCE;
  std::string line, prev;
  int entries = 0;
  while (std::getline(f, line)) {
    const bool entry = line.rfind("PARAM_ADD", 0) == 0 || line.rfind("LOG_ADD", 0) == 0;
    if (entry) {
      entries++;
      const bool doc = prev.find("*/") != std::string::npos &&
                       (prev.find("@brief") != std::string::npos || prev.rfind(" */", 0) == 0);
      EXPECT_TRUE(doc) << "no doc comment before: " << line;
      EXPECT_EQ(line.find("_CORE"), std::string::npos) << line;
    }
    if (!line.empty()) prev = line;
  }
  EXPECT_GT(entries, 40);
}

}  // namespace
