// The air-time medium between epochs (issue 23): takes every agent's frames of
// epoch k, decides those of epoch k - 1 against everything that could overlap
// them, and fills each receiver's inbox for epoch k + 1 (airtime.h). Runs on
// one thread in (start time, sender) order, so nothing depends on scheduling.
// Who can hear whom: every agent (no range limit) or the sender's neighbour
// list (twr_range_m, refreshed by the world every 100 ms) checked against the
// exact distance at the frame's tick, once per frame when it is sent.
// Collisions by one sweep over the frames in (start, sender) order with a fixed
// state per agent (overlap_sweep.h): O(1) per reception, no list of frames on air.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "airtime.h"
#include "broadcast_node.h"
#include "overlap_sweep.h"
#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"

namespace uwbsim::airtime {

/// What the medium needs of each agent: its radio (where the agent writes its true position at every
/// tick of the current epoch: feed), the agents within range (null: everyone), and its counters.
struct AirPort {
  BroadcastNode* node;
  const std::vector<int>* neighbours;
  AgentResult* counts;
};

class AirMedium {
 public:
  explicit AirMedium(const Scenario& s);
  /// After epoch k: frames of epoch k in, frames of epoch k - 1 decided and delivered.
  void epoch(int64_t k, std::vector<AirPort>& ports);
  /// The agents of `ports` (all of them, the same at every call) write their true position at each tick
  /// into the medium's array as they step (BroadcastNode::air_pos), so the medium reads no agent's
  /// records after the epoch. Once, before the first epoch.
  void feed(std::vector<AirPort>& ports);

 private:
  /// One epoch's frames in (start, sender) order; frame i reaches the receptions first[i] .. first[i + 1]
  /// (the receivers in range, by agent id within a frame), in arrays by field: the sweep reads only the
  /// receivers, and the arrival times and positions are read for the frames delivered.
  struct Epoch {
    std::vector<AirFrame> frames;
    std::vector<uint32_t> first;
    std::vector<uint32_t> rx;       // the receiver
    std::vector<uint8_t> overlap;   // kOwnOverlap | kOtherOverlap: what it overlaps there (frames decided now)
    std::vector<double> rx_s;       // true arrival time
    std::vector<Point2> rx_at;      // the receiver's true position at the frame's tick (channel on only)
  };
  void hear(const AirFrame& f, std::vector<AirPort>& ports, Epoch& e);

  const Scenario& S;
  // Epochs k - 2, k - 1, k by k % 3. Epoch k - 1's frames stay put until the call after next: the
  // inboxes point into them (BcastRx::frame) while the agents run epoch k + 1.
  std::array<Epoch, 3> ep_;
  OverlapSweep sweep_;
  std::vector<SweepFrame> order_;  // the sweep's frames in (start, sender) order
  struct Received {  // a reception of the decided epoch that reaches its receiver's inbox
    uint32_t receiver, frame, rx;
  };
  std::vector<Received> received_;
  std::vector<uint32_t> inbox_at_;  // per receiver, where its frames go in staged_
  std::vector<BcastRx> staged_;     // the received frames grouped by receiver
  std::vector<Rng> loss_;  // per receiver (channel on)
  // The agents' true positions at the ticks of the current epoch: pos_[tick * n + agent], written by the
  // agents as they step (feed), read by every frame's receivers.
  std::vector<Point2> pos_;
  struct Key {  // a frame of the current epoch: its sweep key and where it waits (agent, outbox index)
    double start_s;
    int sender;
    uint32_t agent, index;
  };
  std::vector<Key> keys_;
  struct Tally {  // one epoch's outcomes at one receiver, added to its counters once the epoch is decided
    int64_t by_outcome[3] = {0, 0, 0};  // half duplex, collided, clear (received or lost)
    int64_t lost = 0;
  };
  std::vector<Tally> tally_;
};

}  // namespace uwbsim::airtime
