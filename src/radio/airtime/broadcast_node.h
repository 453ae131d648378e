// One agent's broadcast swarm-ranging radio in the simulator (issue 23): the
// firmware's protocol (firmware/src/ranging/uwb_swarm_ranging.c) with this
// radio's drifting clock. Every period (bcast_period_ms plus a random back-off
// in [0, bcast_jitter_ms)) the agent builds its frame with the delayed-TX time
// of its own clock and hands it to the air-time medium (air_medium.h); the
// frames the medium decoded for it come back with their true arrival times,
// which its clock stamps, and the protocol turns them into DS-TWR ranges.
// Range noise: the protocol's range from the stamps (true distances, both
// clocks' drifts) plus N(0, sigma_twr^2), or the channel's LOS/NLOS error when
// channel != off (SPEC 3.5, 3.6), plus issue 20's antenna-delay bias.
// The adversary (issue 24, src/adversary/adversary.h) acts here as on TDMA's dynamic anchor: a liar's
// frames carry its false estimate, a link with an attacked agent measures offset_m longer, a jammed one
// loses its frames at the receiver with probability jam_loss (counted as twr_lost).
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "airtime.h"
#include "uwb_swarm_ranging.h"
#include "../twr_measurement.h"
#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim {

class Ekf;

/// A decoded frame waiting for its receiver's tick.
struct BcastRx {
  int64_t deliver_tick = 0;
  int sender = 0;
  double rx_s = 0;
  const airtime::AirFrame* frame = nullptr;  // the medium's copy: valid until the epoch after delivery
};

struct BroadcastNode {
  std::unique_ptr<uwb_sr_t> sr;  // the firmware's state (2.3 KB: kept off the agent's own struct)
  double drift = 0, offset_s = 0;  // local = (1 + drift) t + offset
  double next_tx_s = 0;
  Rng jitter, noise;
  Rng jam;  // adversary=jam: its frames lost at this radio (the adversary's own stream)
  std::vector<airtime::AirFrame> outbox;  // this epoch's frames (written by the agent, taken by the medium)
  std::vector<BcastRx> inbox;             // decoded frames of the next epoch, (deliver_tick, sender) order
  size_t inbox_next = 0;
  int64_t refused = 0;                    // frames the protocol refused (by reason in sr->counts)
  // Where the agent puts its true position at each tick of the epoch for the medium (AirMedium::feed):
  // air_pos[tick_in_epoch * air_stride] (null: no medium, not broadcasting).
  Point2* air_pos = nullptr;
  size_t air_stride = 0;

  uint64_t ticks(double t_s) const;       // the DW1000 clock (40 bits) at true time t_s
  uint32_t ms(double t_s) const;          // its millisecond count
};

void broadcast_init(const Scenario& s, int id, BroadcastNode& b);

/// Tick t: builds and queues this agent's frame when its period is due (estimate and covariance of `ekf`).
void broadcast_act(const Scenario& s, BroadcastNode& b, int64_t t, double true_x_m, double true_y_m, const Ekf& ekf);

/// Tick t: the frames delivered at t through the protocol; ranges into `pending` (counted in c), each with
/// its anchor for the filter's state now (`est`; bcast_align).
void broadcast_input(const Scenario& s, BroadcastNode& b, int id, int64_t t, double true_x_m, double true_y_m,
                     const Ekf& est, std::vector<TwrDelivery>& pending, AgentResult& c);

}  // namespace uwbsim
