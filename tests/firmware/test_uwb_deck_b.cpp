// The deck-B driver on the platform fakes: init on its own pins, ranging with
// simulated peers in the fake air, estimator queue, params changed in flight
// (scheme, enable, rate) and log variables.
#include <gtest/gtest.h>

#include <cmath>

#include "fake_platform.hpp"
#include "swarm.hpp"

extern "C" {
#include "fake_kalman.h"
#include "uwb_deck_b.h"
void EXTI12_Callback(void);
}

namespace {

using fake::Air;
using fake::Platform;

constexpr int kPeers = 2;  // simulated agents 0, 1; deck B is agent 2

class DeckB : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    swarm = new fake::Swarm(kPeers, UWB_SCHEME_CU, 10.0f, 2.5, 5);
    Platform::Get().Reset();
    Platform::Get().dw1000_cs_pins = {DECK_GPIO_IO2.id};
    ASSERT_EQ(fake::SetParam("uwbB", "agentId", kPeers), 0);
    ASSERT_EQ(fake::SetParam("uwbB", "nAgents", kPeers + 1), 0);
    const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
    ASSERT_NE(d, nullptr);
    DeckInfo info{};
    d->init(&info);
    ASSERT_TRUE(d->test());
    dwDevice_t *dev = uwbDeckBDevice();
    Air::Get().Config(dev).x_m = 0.0;  // at the origin, peers on a 2.5 m circle
    Air::Get().Config(dev).y_m = 0.0;
    fakeKalman.x = 0.0f;
    fakeKalman.y = 0.0f;
    Platform::Get().read_input = [](int pin) {
      return pin == DECK_GPIO_IO4.id && Air::Get().IrqPending(uwbDeckBDevice()) ? 1 : 0;
    };
    swarm->foreign_irq = [](dwDevice_t *) { EXTI12_Callback(); };
    for (int i = 0; i < kPeers; i++) (*swarm)[i].cfg.n_agents = kPeers + 1;
    swarm->StartAll();
  }
  static void TearDownTestSuite() {
    delete swarm;
    swarm = nullptr;
  }
  void SetUp() override {
    fake::SetParam("uwbB", "enable", 1);
    fake::SetParam("uwbB", "scheme", UWB_SCHEME_CU);
    fake::SetParam("uwbB", "rateHz", 10);
  }
  // Run the deck task (and, through its blocking calls, the air and peers).
  static void RunTaskMs(double ms) {
    const uint64_t end = Air::Get().NowUs() + static_cast<uint64_t>(ms * 1000);
    while (Air::Get().NowUs() < end) uwbDeckBTaskStep();
  }
  static double Log(const char *name) {
    double v = NAN;
    EXPECT_TRUE(fake::ReadLog("uwbB", name, &v)) << name;
    return v;
  }
  static std::vector<distanceMeasurement_t> Distances() {
    std::vector<distanceMeasurement_t> out;
    for (const auto &m : Platform::Get().measurements)
      if (m.type == MeasurementTypeDistance) out.push_back(m.data.distance);
    return out;
  }
  static fake::Swarm *swarm;
};
fake::Swarm *DeckB::swarm = nullptr;

TEST_F(DeckB, InitUsesItsOwnPinsChannelAndInterruptLine) {
  const auto &p = Platform::Get();
  for (int pin : p.touched_pins) {
    EXPECT_TRUE(pin == DECK_GPIO_IO2.id || pin == DECK_GPIO_IO4.id || pin == DECK_GPIO_TX2.id) << pin;
  }
  ASSERT_FALSE(p.spi_log.empty());
  for (const auto &t : p.spi_log) EXPECT_EQ(t.cs_pin_id, DECK_GPIO_IO2.id);
  EXPECT_EQ(p.spi_errors, 0);
  EXPECT_EQ(p.spi_depth, 0);
  EXPECT_EQ(p.level[DECK_GPIO_IO2.id], HIGH) << "CS released";
  EXPECT_EQ(p.mode[DECK_GPIO_TX2.id], INPUT) << "reset released, never driven high";
  EXPECT_EQ(uwbDeckBDevice()->channel, CHANNEL_5);
  ASSERT_EQ(p.exti_sources.size(), 1u);
  EXPECT_EQ(p.exti_sources[0].first, EXTI_PortSourceGPIOC);
  EXPECT_EQ(p.exti_sources[0].second, EXTI_PinSource12);
  ASSERT_EQ(p.exti_lines.size(), 1u);
  EXPECT_EQ(p.exti_lines[0], EXTI_Line12);
  ASSERT_EQ(p.tasks.size(), 1u);
  EXPECT_EQ(p.tasks[0].name, "UWBB");
}

TEST_F(DeckB, RangesPeersAndFeedsTheEstimatorQueue) {
  Platform::Get().measurements.clear();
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
  // the peers range deck B too, with its Finals carrying the Kalman covariance
  EXPECT_GT((*swarm)[0].twr.peers[kPeers].ranges, 5u);
}

TEST_F(DeckB, SchemeChangedInFlight) {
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

TEST_F(DeckB, DisabledInFlightThenReenabled) {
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
  // the two simulated peers keep ranging each other meanwhile
  const uint32_t r = (*swarm)[0].twr.peers[1].ranges;
  RunTaskMs(500);
  EXPECT_GT((*swarm)[0].twr.peers[1].ranges, r);

  ASSERT_EQ(fake::SetParam("uwbB", "enable", 1), 0);
  RunTaskMs(1500);
  EXPECT_GT(Air::Get().Stats(uwbDeckBDevice()).tx_frames, tx_before);
  EXPECT_FALSE(Distances().empty());
}

TEST_F(DeckB, RateParamClampedToBudget) {
  ASSERT_EQ(fake::SetParam("uwbB", "rateHz", 100), 0);
  RunTaskMs(50);
  EXPECT_NEAR(Log("rateHz"), 400.0 / (3 * (kPeers + 1)), 0.5);
  ASSERT_EQ(fake::SetParam("uwbB", "rateHz", 10), 0);
  RunTaskMs(50);
  EXPECT_NEAR(Log("rateHz"), 10.0, 0.1);
}

TEST_F(DeckB, InvalidParamsStopRangingWithAMessage) {
  Platform::Get().debug_lines.clear();
  ASSERT_EQ(fake::SetParam("uwbB", "agentId", 9), 0);
  RunTaskMs(200);
  EXPECT_EQ(Log("phase"), UWB_TWR_DISABLED);
  bool said = false;
  for (const auto &l : Platform::Get().debug_lines) said |= l.find("invalid params") != std::string::npos;
  EXPECT_TRUE(said);
  ASSERT_EQ(fake::SetParam("uwbB", "agentId", kPeers), 0);
  RunTaskMs(100);
  EXPECT_NE(Log("phase"), UWB_TWR_DISABLED);
}

TEST_F(DeckB, ParamAndLogNames) {
  const auto params = fake::ParamNames("uwbB");
  for (const char *n : {"enable", "scheme", "agentId", "nAgents", "rateHz", "sigmaTwr", "antDelay"}) {
    EXPECT_NE(std::find(params.begin(), params.end(), n), params.end()) << n;
  }
  const auto deck = fake::ParamNames("deck");
  EXPECT_NE(std::find(deck.begin(), deck.end(), "uwbPeerB"), deck.end());
  EXPECT_EQ(fake::SetParam("deck", "uwbPeerB", 0), -1) << "read-only";
  const auto logs = fake::LogNames("uwbB");
  for (const char *n : {"rng0", "rng7", "R0", "R7", "nOk", "nTimeout", "nBadFrm", "nSkip", "rateHz", "lost", "covSrc"}) {
    EXPECT_NE(std::find(logs.begin(), logs.end(), n), logs.end()) << n;
  }
}

}  // namespace
