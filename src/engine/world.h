// The mutable state of one run (the MuJoCo "data"): every agent, every dynamic
// anchor, the static anchors' schedules and the radio buffers between them.
// An epoch is E = twr_latency ticks (see README.md beside this file):
//   * in parallel, each agent steps through the epoch (agent_step), reading the
//     static packets and TWR deliveries prepared for it and writing only its own
//     state, its published per-tick state and its TWR requests;
//   * then, on one thread, the radio medium (radio_between_epochs) answers the
//     epoch's requests (replies land exactly twr_latency later, i.e. in the next
//     epoch), produces the next epoch's static packets and refreshes the
//     neighbour lists. Every buffer has one writer at a time, and everything is
//     merged in (tick, sender) order, so no result depends on scheduling.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "../adversary/bystander.h"
#include "../agent/agent.h"
#include "../radio/airtime/air_medium.h"
#include "../radio/tdoa_anchor.h"
#include "../radio/twr_measurement.h"
#include "../estimator/central_ekf.h"
#include "../reference/reference.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim {

struct World {
  const Scenario& S;
  EpochInput input;  // what every agent reads in the current epoch (flags set between epochs)
  std::vector<AgentSim> agents;
  std::vector<DynamicAnchor> dyn;
  std::vector<TdmaState> tdma;              // static anchor j's schedule state
  std::vector<AnchorPacket> packets;        // all static packets of the current epoch, (tick, anchor) order
  // Scratch of the radio medium, kept to avoid allocating every epoch.
  std::vector<AnchorPacket> anchor_out;
  std::vector<int> bucket_start, bucket_fill, touched;
  std::vector<TwrRequest> bucketed;
  std::vector<int> neighbour_count;  // size of each agent's neighbourhood, itself included
  std::vector<int64_t> grid_head;    // spatial hash for range-limited ranging
  std::vector<int> grid_next;
  std::unique_ptr<Reference> reference;  // oracle=on: the oracle and the bound, fed between epochs
  std::unique_ptr<CentralEkf> joint;     // scheme central: the one filter of the swarm (src/beacons/central/)
  std::unique_ptr<Bystander> bystander;  // adversary = replay | forge (src/adversary/bystander.h)
  std::unique_ptr<airtime::AirMedium> air;  // ranging_protocol = broadcast: the air-time medium (issue 23)
  std::vector<airtime::AirPort> ports;       // its view of every agent
  double pair_s = 0;                         // ordered pairs within range x simulated seconds (pair_range_hz)

  explicit World(const Scenario& s) : S(s) {}
  int64_t epochs() const { return (S.total_ticks + S.epoch_ticks - 1) / S.epoch_ticks; }
};

/// Builds the world: agents at the start of their plans, epoch 0's static packets.
std::unique_ptr<World> make_world(const Scenario& s, bool logging);

/// Agent i's step in epoch k (the parallel part of an epoch).
inline void world_agent_step(World& w, int i, int64_t k) { agent_step(w.S, w.input, w.agents[static_cast<size_t>(i)], k); }

/// The serial part after every agent finished epoch k: TWR replies, the next static packets, neighbours.
void radio_between_epochs(World& w, int64_t k);

/// Collects the results after the last epoch.
RunResult world_results(const World& w);
/// Moves the buffered log rows out, sorted by (tick, id).
std::vector<SampleView> take_log_rows(World& w);
/// Snapshot for observers.
std::vector<AgentView> agent_views(const World& w);
/// Moves the recorded measurement events out, in (tick, receiver) order.
std::vector<MeasurementEvent> take_events(World& w);

}  // namespace uwbsim
