// Deck B on a crazyflie-firmware tree without firmware/patches applied: the
// weak estimatorKalmanGetPositionCovXY is absent, so the driver falls back to
// kalman.varX / kalman.varY from the log table with no cross-term; scheme 5
// (ci), which needs the patch's covariance scale, is refused.
#include <gtest/gtest.h>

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

TEST(DeckBUnpatched, FallsBackToDiagonalVariances) {
  fake::Swarm swarm(1, UWB_SCHEME_CU, 10.0f, 3.0, 2);
  Platform::Get().Reset();
  Platform::Get().dw1000_cs_pins = {UWB_DECK_B_CS_PIN.id};
  ASSERT_EQ(fake::SetParam("uwbB", "agentId", 1), 0);
  ASSERT_EQ(fake::SetParam("uwbB", "nAgents", 2), 0);
  const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
  ASSERT_NE(d, nullptr);
  DeckInfo info{};
  d->init(&info);
  ASSERT_TRUE(uwbDeckBIsInit());
#ifdef FAKE_SWARM_AUTH
  std::vector<uint8_t> key = {UWB_DECK_B_KEY_PACKET_MAGIC0, UWB_DECK_B_KEY_PACKET_MAGIC1, UWB_DECK_B_KEY_PACKET_SET};
  const auto kb = fake::TestSwarmKeyBytes();
  key.insert(key.end(), kb.begin(), kb.end());
  Platform::Get().appchannel_rx.push_back(key);
#endif
  Platform::Get().read_input = [](int pin) {
    return pin == UWB_DECK_B_IRQ_PIN.id && Air::Get().IrqPending(uwbDeckBDevice()) ? 1 : 0;
  };
  swarm.foreign_irq = [](dwDevice_t *) { UWB_DECK_B_EXTI_CALLBACK(); };
  swarm[0].cfg.n_agents = 2;
  swarm[0].Start();
  fakeKalman.x = 0;
  fakeKalman.y = 0;
  fakeKalman.pxx = 0.25f;
  fakeKalman.pxy = 0.2f;  // invisible without the patch
  while (Air::Get().NowUs() < 2000000u) uwbDeckBTaskStep();
  double cov_src = -1;
  ASSERT_TRUE(fake::ReadLog("uwbB", "covSrc", &cov_src));
  EXPECT_EQ(cov_src, UWB_COV_SRC_DIAG_ONLY);
  // the peer (agent 0) received deck B's Finals: pxx from varX, pxy = 0
  const auto &peer = swarm[0];
  ASSERT_GT(peer.twr.peers[1].ranges, 0u);
  ASSERT_FALSE(peer.fused.empty());
  // scheme 5 (ci) needs the patched estimator's covariance scale: refused, ranging stops
  EXPECT_NE(uwbDeckBEngine()->phase, UWB_TWR_DISABLED);
  ASSERT_EQ(fake::SetParam("uwbB", "scheme", UWB_TWR_SCHEME_CI), 0);
  const uint64_t until = Air::Get().NowUs() + 300000u;
  while (Air::Get().NowUs() < until) uwbDeckBTaskStep();
  EXPECT_EQ(uwbDeckBEngine()->phase, UWB_TWR_DISABLED);
}

}  // namespace
