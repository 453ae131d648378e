// The air-time medium between epochs (issue 23): takes every agent's frames of
// epoch k, decides those of epoch k - 1 against everything that could overlap
// them, and fills each receiver's inbox for epoch k + 1 (airtime.h). Runs on
// one thread in (start time, sender) order, so nothing depends on scheduling.
// Who can hear whom: every agent (no range limit) or the sender's neighbour
// list (twr_range_m, refreshed by the world every 100 ms) checked against the
// exact distance at the frame's tick, once per frame when it is sent.
// Collisions by one sweep over the frames in (start, sender) order with the
// frames still on air at each receiver: O(receptions), no per-receiver merge.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "airtime.h"
#include "broadcast_node.h"
#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"

namespace uwbsim::airtime {

/// What the medium needs of each agent: its radio, its true position at every tick of the current epoch,
/// the agents within range (null: everyone), and its counters.
struct AirPort {
  BroadcastNode* node;
  const std::vector<AgentPub>* pubs;  // one per tick of the current epoch: tick mod epoch_ticks
  const std::vector<int>* neighbours;
  AgentResult* counts;
};

class AirMedium {
 public:
  explicit AirMedium(const Scenario& s);
  /// After epoch k: frames of epoch k in, frames of epoch k - 1 decided and delivered.
  void epoch(int64_t k, std::vector<AirPort>& ports);

 private:
  enum : uint8_t { kOwnOverlap = 1, kOtherOverlap = 2 };
  struct Rx {  // one frame at one receiver in range
    int receiver;
    uint8_t overlap;  // kOwnOverlap | kOtherOverlap: what it overlaps at that receiver (frames decided now)
    double rx_s;
    double rx_x_m, rx_y_m;  // the receiver's true position at the frame's tick
  };
  /// One epoch's frames in (start, sender) order; frame i reaches rx[first[i] .. first[i + 1]).
  struct Epoch {
    std::vector<AirFrame> frames;
    std::vector<uint32_t> first;
    std::vector<Rx> rx;
  };
  /// A frame still on air at a receiver during the sweep: its end, and the reception to mark (decided
  /// frames only) or its own transmission.
  struct OnAir {
    double end_s;
    uint32_t rx;
    bool decided, own;
  };
  void hear(const AirFrame& f, std::vector<AirPort>& ports, std::vector<Rx>& out);
  void sweep(const AirFrame& g, Epoch& e, uint32_t i, bool decided, Epoch& dec);

  const Scenario& S;
  // Epochs k - 2, k - 1, k by k % 3. Epoch k - 1's frames stay put until the call after next: the
  // inboxes point into them (BcastRx::frame) while the agents run epoch k + 1.
  std::array<Epoch, 3> ep_;
  std::vector<std::vector<OnAir>> on_air_;  // per receiver, during one sweep
  std::vector<int> touched_;  // receivers with something in their inbox
  std::vector<std::pair<uint8_t, uint32_t>> order_;  // the sweep's frames (epoch slot, index) in (start, sender) order
  std::vector<Rng> loss_;  // per receiver (channel on)
  std::vector<const AgentPub*> pubs_;  // per agent, its positions of the current epoch (AirPort::pubs' data)
  struct Tally {  // one epoch's outcomes at one receiver, added to its counters once the epoch is decided
    int64_t half_duplex = 0, collided = 0, lost = 0, received = 0;
  };
  std::vector<Tally> tally_;
};

}  // namespace uwbsim::airtime
