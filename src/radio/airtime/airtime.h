// The air-time radio (issue 23, docs/ranging.md): a frame occupies the channel
// for its duration on air (DW1000 preamble, SFD, PHY header, Reed-Solomon coded
// data at the data rate), unslotted; a receiver loses a frame that overlaps
// another frame it can hear, or one of its own transmissions (half duplex), and
// the UWB channel (SPEC 3.6, when on) and the range limit drop frames per link.
// So the rate of ranges is a result of the medium, not a setting.
//
// Timing: frames starting in epoch k are decided in the medium call after
// epoch k + 1, when every frame that could overlap them is known (a frame is
// shorter than an epoch), and are delivered twr_latency after that, so a
// broadcast reaches its receivers' filters 2 x twr_latency after it was sent.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "uwb_swarm_ranging.h"

namespace uwbsim::airtime {

/// On-air bytes of a full broadcast frame: the payload with 10 entries and its trailer, plus the FCS.
constexpr int kBroadcastFrameBytes = static_cast<int>(UWB_SR_MAX_FRAME_BYTES) + 2;

/// Air time (s) of a frame of `bytes` (payload + 2-byte FCS) with `preamble_symbols` of preamble at
/// `data_kbps` (110, 850 or 6800), PRF 64 MHz: preamble + SFD + PHR + data with its Reed-Solomon parity.
double frame_airtime_s(int preamble_symbols, int data_kbps, int bytes);

/// One transmission: when (true time), who, how long, and what a receiver needs of it.
struct AirFrame {
  double start_s = 0, end_s = 0;
  int sender = 0;
  int64_t tick = 0;           // the tick it started in
  double x_m = 0, y_m = 0;    // sender's true position then
  std::array<uint8_t, UWB_SR_MAX_FRAME_BYTES> bytes{};
  uint8_t len = 0;
  uwb_sr_opened_t opened{};   // its tag checked once with the swarm key (peer_auth on), for every receiver
};

/// A frame one receiver decoded, to be handed to it at deliver_tick.
struct AirDelivery {
  int64_t deliver_tick = 0;
  int sender = 0;
  double rx_s = 0;            // true arrival time (start + time of flight)
  double dist_m = 0;          // true distance at the sender's tick
  const AirFrame* frame = nullptr;  // valid until the medium's next call
};

/// Per-receiver tallies (into the agent's counters).
struct AirCounts {
  int64_t frames_sent = 0, frames_received = 0, frames_collided = 0, frames_half_duplex = 0, frames_lost = 0;
};

}  // namespace uwbsim::airtime
