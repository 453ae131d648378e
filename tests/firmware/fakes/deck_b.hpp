// Driving deck B's driver in a fake-air test: the ground tool's key packet, the
// deck task run for a while (through its blocking calls the air and the peers
// run too), and its log variables. Used by the deck-B tests and the broadcast
// swarm test.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "fake_air.hpp"
#include "fake_platform.hpp"

extern "C" {
#include "uwb_deck_b.h"
}

namespace fake::deck_b {

// The ground tool's key packet (uwb_deck_b.h), delivered at the next task step.
inline void ProvideKey(const std::vector<uint8_t> &key) {
  std::vector<uint8_t> p = {UWB_DECK_B_KEY_PACKET_MAGIC0, UWB_DECK_B_KEY_PACKET_MAGIC1, UWB_DECK_B_KEY_PACKET_SET};
  p.insert(p.end(), key.begin(), key.end());
  Platform::Get().appchannel_rx.push_back(p);
}

inline void RunTaskMs(double ms) {
  const uint64_t end = Air::Get().NowUs() + static_cast<uint64_t>(ms * 1000);
  while (Air::Get().NowUs() < end) uwbDeckBTaskStep();
}

// A `uwbB` log variable (the test fails where it does not exist).
inline double Log(const char *name) {
  double v = NAN;
  EXPECT_TRUE(ReadLog("uwbB", name, &v)) << name;
  return v;
}

}  // namespace fake::deck_b
