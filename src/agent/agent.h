// One agent: its vehicle and attitude loop, its controller, the estimator it owns, its sensors and
// radios, and what it measured of itself (metrics, log rows, events, the tape). Its tick is three
// stages, run by the one loop of every engine (src/engine/step.cpp): agent_sense (radio input; at an
// EKF tick the EstimatorInput), the estimator's step (its own, or the swarm's joint filter), then
// agent_sample and agent_act (publish, request, control, vehicle, sensors).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "../adversary/peer_check.h"
#include "../estimators/estimator.h"
#include "../estimators/tape.h"
#include "../metrics/metrics.h"
#include "../radio/airtime/broadcast_node.h"
#include "../radio/tdoa_anchor.h"
#include "../radio/tdoa_measurement.h"
#include "../radio/twr_measurement.h"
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
  EstimatorStart start;                 // its initial estimate (the same draws whatever the estimator)
  std::unique_ptr<AgentEstimator> est;  // its own estimator (--set estimator); null when the joint filter steers
  Ekf view;                             // scheme central: its block of the joint filter
  const Ekf& estimate() const { return est ? est->estimate() : view; }

  // Sensors.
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

  // The sense stage.
  std::vector<TwrDelivery> twr_pending;  // arrived, waiting for the next EKF tick
  size_t packet_cursor = 0, inbox_cursor = 0;  // into the epoch's anchor packets and the inbox
  EstimatorInput input;                        // the current EKF tick's input
  int last_peer = -1;                          // peer of the latest applied TWR update in the last epoch
  BroadcastNode bcast;                         // ranging_protocol = broadcast: its swarm-ranging radio (issue 23)

  PeerCheckState check;     // the per-peer consistency test (peer_check = on)
  PeerRx rx;                // replay windows of the peers whose replies it opened (peer_auth = on)
  PeerRx rx_req;            // pairwise: replay windows of the peers whose requests it opened (their request counters)
  uint32_t request_ctr = 0; // frame counter of its requests (the replies are bound to it)

  AgentTotals totals;                     // metrics and counters
  std::vector<SampleView> log_rows;       // when logging
  std::vector<MeasurementEvent> events;   // when an observer wants them
  std::vector<TapeStep> tape;             // this epoch's EKF steps, when the oracle or a flight log reads them
};

/// What the whole swarm shares in one epoch (read only during the step).
struct EpochInput {
  const std::vector<AnchorPacket>* packets;  // every static-anchor packet of the epoch, (tick, anchor) order
  bool logging = false;
  bool record_events = false;
  bool ranging_all_peers = true;  // no range limit: round-robin over every peer
  bool tape = false;              // record the tape (the oracle, a flight log)
};

/// Sets agent `id` up at the start of its plan (vehicle, its initial estimate, its estimator unless
/// `joint` (the swarm's joint filter steers it), sensors).
void agent_init(const Scenario& s, int id, AgentSim& a, bool joint);

/// A hint that changes no result: asks the cache for the agent's own struct (deep = false), or for what
/// it points to that its next epoch reads (deep = true: its radio's table, vehicle, estimator, buffers).
/// For the serial engine, whose agents' state outgrows the cache in a large swarm.
void agent_prefetch(const AgentSim& a, bool deep);

/// Start of epoch k: clears the epoch's buffers and cursors.
void agent_epoch_begin(AgentSim& a);

/// Sense stage of tick t (SPEC 7): the anchor packets of the tick into the TDOA receiver (the agent's own
/// truth decides what it hears; lost ones counted), the TWR deliveries of the tick into twr_pending; at an
/// EKF tick (`ekf`), a.input gets what the estimator consumes (and twr_pending is emptied into it).
void agent_sense(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t, bool ekf);

/// The books an estimator step writes into (the agent's counters, peer test and events).
EstimatorBooks agent_books(const EpochInput& in, AgentSim& a);

/// After the estimate of an EKF tick: metrics (SPEC 6), trace hash, log row, the tape.
void agent_sample(const Scenario& s, const EpochInput& in, AgentSim& a);

/// The rest of tick t: publish the estimate and send the ranging request when due (SPEC 5), the
/// controller on the estimate when `control` (its tick), then the vehicle, the accelerometer and the Flowdeck.
void agent_act(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t, bool control);

}  // namespace uwbsim
