// Pin assignment: deck A (upstream Loco deck, TDoA3), deck B (this driver)
// and the Flow deck v2 together pass upstream's deck GPIO/peripheral
// conflict rule. The upstream drivers' claims are restated here from
// crazyflie-firmware (locodeck.c, flowdeck_v1v2.c) at commit
// 2a18fc299d7b48cf094d26c38a79f33dec64b5d7.
#include <gtest/gtest.h>

#include <vector>

#include "fake_platform.hpp"

extern "C" {
#include "uwb_deck_b.h"
}

namespace {

struct Claim {
  const char *name;
  uint32_t gpio;
  uint32_t periph;
};

// Upstream's rule (deck_info.c): no GPIO may be claimed twice; peripherals
// may be shared only if they are buses (SPI, I2C).
bool Conflicts(const std::vector<Claim> &decks) {
  uint32_t gpio = 0, periph = 0;
  for (const auto &d : decks) {
    const uint32_t shared = periph & d.periph;
    if (shared & ~static_cast<uint32_t>(DECK_USING_I2C | DECK_USING_SPI)) return true;
    if (gpio & d.gpio) return true;
    gpio |= d.gpio;
    periph |= d.periph;
  }
  return false;
}

const Claim kLocoA{"bcLoco", DECK_USING_IO_1 | DECK_USING_PC10 | DECK_USING_PC11, DECK_USING_SPI};
const Claim kLocoAltPins{"bcLoco (alt pins)", DECK_USING_IO_1 | DECK_USING_IO_2 | DECK_USING_IO_3, DECK_USING_SPI};
const Claim kFlow2{"bcFlow2", DECK_USING_IO_3, DECK_USING_I2C | DECK_USING_SPI};

Claim DeckB() {
  const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
  EXPECT_NE(d, nullptr);
  return Claim{d->name, d->usedGpio, d->usedPeriph};
}

TEST(DeckPins, TwoLocoDecksAndFlowDeckAreConflictFree) {
  EXPECT_FALSE(Conflicts({kLocoA, DeckB(), kFlow2}));
  EXPECT_FALSE(Conflicts({kFlow2, DeckB(), kLocoA}));  // enumeration order does not matter
}

TEST(DeckPins, DeckBClaimsExactlyItsThreePinsAndTheSharedSpiBus) {
  const Claim b = DeckB();
  EXPECT_EQ(b.gpio, static_cast<uint32_t>(DECK_USING_IO_2 | DECK_USING_IO_4 | DECK_USING_PA2));
  EXPECT_EQ(b.periph, static_cast<uint32_t>(DECK_USING_SPI));
}

TEST(DeckPins, WhyDeckBNeedsItsOwnIdentityAndDeckAItsDefaultPins) {
  // A second deck still identifying as bcLoco would bind upstream's driver twice.
  EXPECT_TRUE(Conflicts({kLocoA, kLocoA, kFlow2}));
  // Deck A on upstream's alternative pins takes IO2 (and IO3, the Flow deck's CS).
  EXPECT_TRUE(Conflicts({kLocoAltPins, DeckB()}));
}

TEST(DeckPins, DeckBIsFoundByNameNotAsALocoDeck) {
  const DeckDriver *d = fake::FindDriver(UWB_DECK_B_NAME);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->vid, 0);  // vid 0: upstream matches by the 1-wire board name
  EXPECT_EQ(d->pid, 0);
  EXPECT_EQ(d->requiredEstimator, StateEstimatorTypeKalman);
  EXPECT_EQ(deckFindDriverByName(const_cast<char *>("uwbPeerB")), d);
}

}  // namespace
