// One agent: its vehicle and attitude loop, its controller, the estimator it
// owns, its sensors and radios, and what it measured of itself (metrics, log
// rows, events). agent_step() advances it by one epoch; the engines only
// schedule calls to it (src/engine/).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "../adversary/peer_check.h"
#include "../estimator/robust.h"
#include "../metrics/metrics.h"
#include "../radio/airtime/broadcast_node.h"
#include "../radio/tdoa_anchor.h"
#include "../radio/tdoa_measurement.h"
#include "../radio/twr_measurement.h"
#include "../reference/reference.h"
#include "../replay/flight_record.h"
#include "pairwise_link.h"
#include "../sensors/accelerometer.h"
#include "../sensors/flow.h"
#include "uwbsim/controller.h"
#include "uwbsim/ekf.h"
#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"
#include "uwbsim/vehicle.h"

namespace uwbsim {

struct AgentSim {
  int id = 0;
  const AgentPlan* plan = nullptr;
  std::unique_ptr<Vehicle> vehicle;
  std::unique_ptr<Controller> controller;
  Ekf ekf;  // the agent's own estimator; the controller reads it
  EkfNoise q{};
  Accelerometer accel;
  FlowDeck flow;             // Flowdeck v2, when flow = on (issue 15)
  FlowReading flow_frame;    // its latest valid frame, waiting for the next EKF tick
  bool flow_waiting = false;
  double tof_height_m = 0;   // its latest VL53L1x reading: the flow model's height
  bool tof_valid = false;
  TdoaReceiver tdoa;
  TwrScheduler twr;
  Rng rng_torque;
  double ax_cmd = 0, ay_cmd = 0;
  TrajSample setpoint{};

  // Radio buffers. Written between epochs by the radio medium (src/engine/world.cpp), read and
  // cleared by this agent's step: single writer at any time, so no lock and no scheduling effect.
  std::vector<TwrDelivery> inbox;    // deliveries of the next epoch, in (tick, sender) order
  std::vector<int> neighbours;       // peers heard at the last epoch end (range-limited ranging only)
  // Written by this agent's step, read between epochs.
  std::vector<AgentPub> pubs;        // this epoch's state, one per tick (when ranging)
  std::vector<TwrRequest> requests;  // this epoch's requests

  std::vector<TwrDelivery> twr_pending;  // arrived, waiting for the next EKF tick
  int last_peer = -1;                    // peer of the latest applied TWR update in the last epoch
  PairwiseLink pw;                       // cross-covariance factors, when the scheme tracks them (SPEC 5.2)
  BroadcastNode bcast;                   // ranging_protocol = broadcast: its swarm-ranging radio (issue 23)

  PeerCheckState check;                 // the per-peer consistency test (peer_check = on)
  PeerRx rx;                            // replay windows of the peers whose frames it opened (peer_auth = on)
  uint32_t request_ctr = 0;             // frame counter of its requests (the replies are bound to it)
  RobustState robust_tdoa, robust_twr;  // the recovery rule's run of rejections, per stream
  RobustCounts robust_counts;           // copied into totals.counts at the end of each step

  AgentTotals totals;  // metrics and counters
  std::vector<SampleView> log_rows;       // when logging
  std::vector<MeasurementEvent> events;   // when an observer wants them
  ReferenceLog ref;                       // what the oracle reads (oracle=on), consumed between epochs
  std::vector<FlightStep> flight;         // --flight-log: this epoch's EKF steps, consumed between epochs
};

/// What the whole swarm shares in one epoch (read only during the step).
struct EpochInput {
  const std::vector<AnchorPacket>* packets;  // every static-anchor packet of the epoch, (tick, anchor) order
  bool logging = false;
  bool record_events = false;
  bool ranging_all_peers = true;  // no range limit: round-robin over every peer
  bool reference = false;         // record ReferenceTicks for the oracle and the bound (oracle=on)
  bool flight_log = false;        // record FlightSteps for --flight-log (src/replay/flight_record.h)
};

/// A TDOA pair into `ekf` (SPEC 4) by the plain or the robust update; true if applied.
/// The one path for the agent's step and the offline replay (src/replay/).
bool filter_tdoa(const Scenario& s, Ekf& ekf, int anchor_i, int anchor_j, double d_m, RobustState& st, RobustCounts& c);

enum class TwrOutcome { kSkipped, kApplied, kRejected };
/// A peer range through the scheme (SPEC 5) into `ekf` (SPEC 4), plain or robust; `z`, `r` get what the
/// filter was given. The one path for the agent's step and the offline replay.
TwrOutcome filter_twr(const Scenario& s, Ekf& ekf, const TwrDelivery& d, RobustState& st, RobustCounts& c, double& z,
                      double& r);

/// Sets agent `id` up at the start of its plan (vehicle, estimator with its initial error, sensors).
void agent_init(const Scenario& s, int id, AgentSim& a);

/// Advances agent `a` through epoch k (ticks [k E, (k+1) E)).
void agent_step(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t k);

// The pieces of agent_step that the central scheme (src/beacons/central/) shares: everything of a tick but the EKF.

/// Radio input of tick t (SPEC 7): the anchor packets of the tick into the TDOA receiver (the agent's own truth
/// decides what it hears; lost ones counted), the TWR deliveries of the tick into twr_pending. `ip` and `id` are the
/// cursors into `pk` and a.inbox, advanced past tick t.
void agent_radio_input(const Scenario& s, AgentSim& a, const std::vector<AnchorPacket>& pk, int64_t t, size_t& ip,
                       size_t& id);

/// The rest of tick t after the EKF work: publish the estimate and send the ranging request when due (SPEC 5),
/// the controller on the estimate when `control` (its tick), then the vehicle, the accelerometer and the Flowdeck.
void agent_act(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t, bool control);

/// Records the TDOA pair the filter gets at this EKF tick for the oracle (after agent_record_reference).
void agent_record_tdoa(AgentSim& a, const TdoaPair& pr);

/// Metrics (SPEC 6), trace hash and log row of agent `a` at EKF tick t (also used by the central scheme).
void agent_sample(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t);

/// Records agent `a`'s EKF tick t for the oracle: truth, the mean accelerometer reading `acc` (predicted
/// over acc.samples ticks of dt_s, none at t = 0) and the TWR ranges waiting in a.twr_pending.
void agent_record_reference(AgentSim& a, int64_t t, const AccelReading& acc, double dt_s);

}  // namespace uwbsim
