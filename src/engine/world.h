// The mutable state of one run (the MuJoCo "data"): every agent, every dynamic
// anchor, the static anchors' schedules and the radio buffers between them.
// An epoch is E = twr_latency ticks (see README.md beside this file):
//   * in parallel, each agent steps through the epoch (step_epoch in step.h: sense,
//     estimate, act, tick by tick), reading the static packets and TWR deliveries
//     prepared for it and writing only its own state, its published per-tick state
//     and its TWR requests (a joint filter steps the whole swarm as one task);
//   * then, on one thread (between_epochs in step.h): the oracle reads the tape;
//     the radio medium answers the epoch's requests (radio_answer; replies land
//     exactly twr_latency later, i.e. in the next epoch); the responders' estimators
//     take their half of the pairwise exchanges as an input; the radio delivers
//     the replies, produces the next epoch's static packets and refreshes the
//     neighbour lists (radio_deliver). The radio medium never touches a filter.
//     Every buffer has one writer at a time, and everything is merged in
//     (tick, sender) order, so no result depends on scheduling.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "../adversary/bystander.h"
#include "../agent/agent.h"
#include "../radio/airtime/air_medium.h"
#include "../radio/tdoa_anchor.h"
#include "../radio/twr_measurement.h"
#include "../beacons/central/joint_filter.h"
#include "../reference/reference.h"
#include "../reference/smoother/smoother_reference.h"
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
  // Spatial hash for range-limited ranging (refresh_neighbours): each agent's cell and position, the
  // same laid out by bucket (grid_start[h] .. grid_start[h + 1]), and scratch.
  struct GridAgent {
    int64_t cx, cy;
    double x_m, y_m;
    int id;
  };
  std::vector<GridAgent> grid_agent, grid_sorted;
  std::vector<uint32_t> grid_start, grid_bucket, grid_fill;
  std::vector<int> grid_scratch;
  std::unique_ptr<Reference> reference;  // oracle=on: the oracle and the bound, fed between epochs
  std::unique_ptr<SmootherReference> smoother;  // reference=smoother: keeps the same tape, solves at the end
  std::unique_ptr<JointFilter> joint;    // scheme central: the one filter of the swarm, steering (src/beacons/central/)
  // A pairwise exchange answered by the responder's dynamic anchor, waiting for the responder's half.
  struct Exchange {
    TwrRequest request;
    TwrDelivery reply;
    TwrRefusal why;
  };
  std::vector<Exchange> exchanges;       // this epoch's, in (responder, tick) order
  std::vector<Exchange> injected;        // pairwise: the bystander's requests its victims opened, in (tick, victim) order
  std::unique_ptr<Bystander> bystander;  // adversary = replay | forge (src/adversary/bystander.h)
  std::unique_ptr<airtime::AirMedium> air;  // ranging_protocol = broadcast: the air-time medium (issue 23)
  std::vector<airtime::AirPort> ports;       // its view of every agent
  double pair_s = 0;                         // ordered pairs within range x simulated seconds (pair_range_hz)

  explicit World(const Scenario& s) : S(s) {}
  int64_t epochs() const { return (S.total_ticks + S.epoch_ticks - 1) / S.epoch_ticks; }
};

/// Builds the world: agents at the start of their plans, epoch 0's static packets.
std::unique_ptr<World> make_world(const Scenario& s, bool logging);

/// The radio medium after every agent finished epoch k: the dynamic anchors answer the requests;
/// plain replies go into the requesters' inboxes, pairwise ones into w.exchanges.
void radio_answer(World& w, int64_t k);
/// Then, for each pairwise exchange: the responder's radio opens the request (peer_auth = on: the tags,
/// the windows, REQ_B bound to REQ_A); `heard` gets the bodies, for the responder's estimator. kLink
/// (counted, nothing applied) if it is refused; x.why if the request was not heard.
TwrRefusal radio_open_request(World& w, const World::Exchange& x, TwrRequest& heard);
/// Then: delivers one exchange's outcome (a reply for kNone, else the refusal counted); a pairwise
/// Report is sealed by the responder's radio (bound to REQ_B), heard by the bystander, opened by the
/// requester's. Returns what the requester got (kLink if its radio refused the Report).
TwrRefusal radio_deliver_exchange(World& w, World::Exchange& x, TwrRefusal why);
/// Pairwise, adversary = replay | forge: the bystander's requests of epoch k, opened by their victims'
/// radios (refused ones counted); those that open go into w.injected for the victims' estimators.
void radio_inject_requests(World& w, int64_t k);
/// Then: the victim's answer to one of them (its Report: heard by the bystander, awaited by nobody).
void radio_answered_injected(World& w, const World::Exchange& x);
/// Then: the bystander's frames, the inboxes in (tick, sender) order, neighbours, the next static packets.
void radio_deliver(World& w, int64_t k);

/// Collects the results after the last epoch.
RunResult world_results(const World& w);
/// Moves the buffered log rows out, sorted by (tick, id).
std::vector<SampleView> take_log_rows(World& w);
/// Snapshot for observers.
std::vector<AgentView> agent_views(const World& w);
/// Moves the recorded measurement events out, in (tick, receiver) order.
std::vector<MeasurementEvent> take_events(World& w);

}  // namespace uwbsim
