// Mutable state of one run (the MuJoCo "data") and the step functions that
// advance it epoch by epoch. Both engines call exactly these functions.
//
// Time is split into epochs of E ticks. In epoch k, concurrently:
//   * static anchor j produces its packets for epoch k+1 (they do not depend
//     on the agents, so producing ahead is exact);
//   * dynamic anchor j answers the TWR requests agents made in epoch k-1
//     with agent j's state at those ticks, for delivery at tick + 2E
//     (epoch k+1): the TWR latency is 2E ticks;
//   * agent i simulates epoch k, reading what was produced for epoch k.
// Buffers are double-buffered by epoch parity and each has one writer, so
// results cannot depend on which thread runs first.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "../beacons/tdoa_anchor/tdoa_anchor.h"
#include "uwbsim/controller.h"
#include "uwbsim/ekf.h"
#include "uwbsim/params.h"
#include "uwbsim/plugins.h"
#include "uwbsim/rng.h"
#include "uwbsim/sim.h"
#include "uwbsim/trajectory.h"
#include "uwbsim/vehicle.h"

namespace uwbsim {

/// What agent j exposes to its dynamic anchor at each tick.
struct AgentPub {
  double true_x_m, true_y_m, est_x_m, est_y_m, pxx, pxy, pyy;
};

/// A TWR request agent `from` made at `tick` (with its own true position).
struct TwrRequest {
  int64_t tick;
  int from, to;
  double true_x_m, true_y_m;
};

/// A TWR exchange delivered to the requester at `deliver_tick`.
struct TwrDelivery {
  int64_t deliver_tick;
  int sender;
  double range_m;
  double peer_x_m, peer_y_m, peer_pxx, peer_pxy, peer_pyy;
};

/// One CSV row.
struct LogRow {
  int64_t tick;
  int id;
  double true_x, true_y, est_x, est_y, sp_x, sp_y, pxx, pxy, pyy, est_vx, est_vy, bias_x, bias_y;
  int in_zone;
};

/// FNV-1a offset basis: the start of every trace hash.
constexpr uint64_t kFnvOffset = 1469598103934665603ULL;

struct AgentSim {
  int id = 0;
  std::unique_ptr<Vehicle> vehicle;
  std::unique_ptr<Controller> controller;
  std::shared_ptr<const Trajectory> trajectory;
  double traj_offset_s = 0;
  Rng rng_accel, rng_torque, rng_tdoa, rng_bias_walk;
  double bias_x = 0, bias_y = 0;
  double acc_sum_x = 0, acc_sum_y = 0;
  int acc_n = 0;
  double ax_cmd = 0, ay_cmd = 0;
  TrajSample setpoint{};
  // TDOA reception
  int last_anchor = -1;
  int64_t last_anchor_tick = 0;
  bool tdoa_pending = false;
  int tdoa_i = 0, tdoa_j = 0;
  double tdoa_d = 0;
  // TWR
  double next_request_tick = 0;
  int rr_next = 0;
  std::vector<TwrDelivery> twr_pending;
  int last_peer = -1;
  // metrics
  double sum_e2 = 0, sum_nees = 0;
  AgentResult res;
  uint64_t trace = kFnvOffset;
  std::vector<LogRow> log_rows;
  std::vector<MeasurementEvent> events;  // only when World::record_events
  // scratch buffer of agent_step, kept to avoid allocating every epoch
  std::vector<TwrDelivery> scratch_deliveries;
};

struct DynamicAnchorSim {
  int id = 0;
  Rng rng_twr;
  double tokens = 1.0;
  int64_t last_tick = 0;
  std::vector<TwrRequest> scratch_requests;
  uint8_t seq = 0;
};

struct World {
  const Params& P;
  SchemeFn scheme;  // empty when ranging is off
  bool ranging = false;
  bool scheme_uses_covariance = false;
  bool logging = false;
  bool record_events = false;  // observers want the measurement events
  int64_t epoch_ticks = 0, total_ticks = 0, twr_latency_ticks = 0;
  EkfNoise q{};
  std::vector<AgentSim> agents;
  std::vector<DynamicAnchorSim> dyn;
  // Double buffers indexed [parity][entity].
  std::vector<AnchorPacket> static_out[2][32];
  std::vector<AnchorPacket> static_merged[2];  // all anchors' packets of an epoch in (tick, anchor) order
  TdmaState anchor_tdma[32];  // static anchor j's schedule state, written only by its step
  std::vector<std::vector<AgentPub>> pubs[2];                // [parity][agent], one per tick of the epoch
  std::vector<std::vector<TwrRequest>> requests[2];          // [parity][agent]
  std::vector<std::vector<std::vector<TwrDelivery>>> inbox[2];  // [parity][receiver][sender]

  explicit World(const Params& p);
  int64_t epochs() const { return (total_ticks + epoch_ticks - 1) / epoch_ticks; }
};

/// Builds the world: plug-ins, trajectories, initial states. Throws InputError.
std::unique_ptr<World> make_world(const Params& p, bool logging);

// Step functions of epoch k (ticks [k E, (k+1) E)).
void static_anchor_step(World& w, int j, int64_t k);
void dynamic_anchor_step(World& w, int j, int64_t k);
void agent_step(World& w, int i, int64_t k);
/// Runs on one thread after every step of epoch k: merges the anchors' packets for epoch k+1 once for all agents.
void end_of_epoch(World& w, int64_t k);

/// Collects the results after the last epoch.
RunResult finish_results(const World& w);
/// Moves the buffered log rows out, sorted by (tick, id).
std::vector<LogRow> take_log_rows(World& w);
/// Snapshot for observers.
std::vector<AgentView> agent_views(const World& w);
/// Moves the recorded measurement events out, in (tick, receiver) order.
std::vector<MeasurementEvent> take_events(World& w);

}  // namespace uwbsim
