// Running one scenario: the entry point shared by the command line, the batch
// runner and the tests.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "uwbsim/params.h"

namespace uwbsim {

struct Scenario;

struct AgentResult {
  int id = 0;
  double rmse_m = 0, nees = 0;
  int64_t samples = 0;
  int64_t tdoa_applied = 0, tdoa_rejected = 0, twr_applied = 0, twr_rejected = 0, twr_skipped = 0;
  // Requests of this agent that got no reply: the peer's packet budget was spent, or the peer was out of range.
  int64_t twr_no_reply_budget = 0, twr_no_reply_range = 0;
  // With oracle=on (SPEC 5.1): the centralised filter beside the run, and the PCRB; rmse_over_bound = rmse_m / bound_m.
  double oracle_rmse_m = 0, oracle_nees = 0, bound_m = 0, rmse_over_bound = 0;
  double smoother_rmse_m = 0, smoother_nees = 0;  // reference=smoother (SPEC 5.3)
  // The Flowdeck (flow = on): frames applied (two scalar updates each), frames the filter rejected, and frames
  // dropped by the sensor's limits (too low, too fast, outlier, no motion) or for want of a ToF height.
  int64_t flow_applied = 0, flow_rejected = 0, flow_dropped = 0;
  // The UWB channel (SPEC 3.6): exchanges and anchor packets lost on the link.
  int64_t twr_no_reply_lost = 0, tdoa_lost = 0;
  // Robust updates (robust != off): rejected, down-weighted (|e| > k), applied by the recovery rule.
  int64_t robust_rejected = 0, robust_downweighted = 0, robust_recovered = 0;
  // Peer defences (issue 24, docs/security.md): peer frames dropped for a bad MAC (forged) or a stale
  // counter (replayed), ranges of excluded peers not fused (peer_check), and each exclusion episode.
  int64_t frames_forged_dropped = 0, frames_replayed_dropped = 0, twr_excluded = 0;
  int64_t frames_injected = 0;  // frames a bystander sent to this agent (adversary = replay | forge)
  // Ranges from agents of adversary_agents that this agent fused (applied by its filter): the damage a liar
  // did before (or between) its exclusions, measured rather than inferred.
  int64_t twr_fused_adversary = 0;
  // Ranging on the radio (issue 23, docs/ranging.md): ranges that reached the filter's queue (either protocol);
  // on the air-time radio (ranging_protocol = broadcast) its frames sent, and the frames sent to it that it
  // decoded, lost in a collision, missed while sending (half duplex), lost on the channel (SPEC 3.6), or that
  // the protocol refused (malformed, forged, replayed, table full: firmware/include/uwb_swarm_ranging.h).
  int64_t ranges_obtained = 0;
  int64_t ranges_unfused = 0;  // broadcast: obtained beyond bcast_fuse_hz, not given to the filter
  int64_t frames_sent = 0, frames_received = 0, frames_collided = 0, frames_half_duplex = 0, frames_lost = 0,
          frames_refused = 0;
  double peer_nis_max = 0;      // peer_check: the largest NIS of any peer's range (what the threshold is chosen on)
  struct BlockedPeer {
    int peer = -1;
    double at_s = 0, until_s = -1;  // simulated seconds; until_s < 0: still excluded at the end
  };
  std::vector<BlockedPeer> blocked_peers;
};

struct GroupResult {
  std::string name;
  std::vector<int> ids;
  double rmse_m = 0, nees = 0;
};

struct RunResult {
  int agents = 0;
  std::string scheme, coverage, engine;
  double ranging_hz = 0;
  uint64_t seed = 0;
  double sim_time_s = 0, rmse_m = 0, nees = 0, wall_s = 0;
  int64_t rejected_updates = 0;
  uint64_t trace_hash = 0;
  std::vector<AgentResult> per_agent;
  std::vector<GroupResult> groups;  // from the preference `groups`
  bool oracle = false;              // oracle=on: the fields below are filled
  double oracle_rmse_m = 0, oracle_nees = 0, bound_m = 0, rmse_over_bound = 0;
  int64_t oracle_rejected = 0;      // measurements the oracle could not apply (degenerate geometry or gated)
  bool smoother = false;            // reference=smoother (SPEC 5.3): the batch MAP smoother's fields below
  double smoother_rmse_m = 0, smoother_nees = 0;
  int smoother_iterations = 0;      // Gauss-Newton passes (src/reference/smoother/smoother.h)
  bool smoother_converged = false;  // the last step moved no position by 1e-6 m or more
  int64_t smoother_dropped = 0;     // measurements whose model was undefined at the solution (not fused)
  // adversary != off or peer_check = on (issue 24): the summary's security keys are written.
  bool security = false;
  std::string adversary, peer_check;
  std::string ranging_protocol;  // tdma | broadcast (written when ranging is on)
  bool ranging = false;
  double pair_range_hz = 0;      // ranges obtained per second per ordered pair within range (issue 23)
};

/// A read-only view of one agent for observers (animation, telemetry).
struct AgentView {
  int id;
  double true_x_m, true_y_m, est_x_m, est_y_m, sp_x_m, sp_y_m, pxx, pxy, pyy;
  double true_vx_mps, true_vy_mps, est_vx_mps, est_vy_mps;
  int last_peer;  // peer of the latest applied TWR update in the last epoch, -1 if none
};

/// One measurement an agent processed: a TDOA pair or a TWR range.
struct MeasurementEvent {
  enum Kind { kTdoa = 0, kTwr = 1 };
  int64_t tick;   // when the EKF processed it
  int kind;
  int receiver;   // agent that updated its filter
  int from, to;   // TDOA: anchors i -> j; TWR: peer (dynamic anchor) id -> receiver
  double value_m; // measured range difference / range (the z the filter got)
  double r_m2;    // measurement variance used
  bool applied;   // false if gated out or skipped
};

/// One sample of agent `id` at an EKF tick with tick % ticks_per_log == 0: a row of the --log CSV
/// and what observers that re-publish the log (LCM telemetry) get.
struct SampleView {
  int64_t tick;
  int id;
  double true_x_m, true_y_m, est_x_m, est_y_m, sp_x_m, sp_y_m, pxx, pxy, pyy, est_vx_mps, est_vy_mps, bias_x_mps2,
      bias_y_mps2;
  int in_zone;
};

struct TapeStep;  // src/estimators/tape.h: one agent's EstimatorInput of one EKF tick and the estimate after it

/// Observers only read: they are called between epochs on one thread, while no
/// step runs, and nothing they do can change a result. The CSV log and the flight
/// log are observers too (src/app/log_observers.h).
class Observer {
 public:
  virtual ~Observer() = default;
  /// Once, before the first epoch: every agent at its start (est_* = its initial estimate).
  virtual void on_start(const std::vector<AgentView>&) {}
  /// True if on_epoch() is wanted (the agents' views and the measurement events of each epoch).
  virtual bool wants_epochs() const { return true; }
  /// After each epoch; `tick` is the first tick not yet simulated. Events are in
  /// (tick, receiver) order. Return false to stop watching (the run goes on).
  virtual bool on_epoch(int64_t tick, const std::vector<AgentView>& agents, const std::vector<MeasurementEvent>& events) = 0;
  /// Once, after the last epoch.
  virtual void on_finish(const RunResult&) {}
  /// True if on_samples() is wanted: the log rows of each epoch, with or without --log.
  virtual bool wants_samples() const { return false; }
  /// Before on_epoch, the log rows of that epoch in (tick, id) order.
  virtual void on_samples(const std::vector<SampleView>&) {}
  /// True if on_tape() is wanted: every agent's EKF steps (the flight log).
  virtual bool wants_tape() const { return false; }
  /// Before on_epoch, the epoch's tape: per agent (id order), its steps in tick order.
  virtual void on_tape(const std::vector<const std::vector<TapeStep>*>&) {}
  /// True if the observer paces the run itself (the animation window, whose `m` key changes the
  /// real-time factor): run_scenario then leaves real_time_factor to it.
  virtual bool paces() const { return false; }
};

struct RunOptions {
  std::vector<Observer*> observers;   // not owned; the logs are observers (src/app/log_observers.h)
  /// Pacing (real_time_factor > 0): called after each epoch with the wall time, in seconds after the
  /// run's start, that the epoch's end is due; empty = sleep until then. Tests record it instead.
  std::function<void(double wall_due_s)> pace;
};

/// Runs one compiled scenario with its engine. Throws what an observer throws, after stopping the run.
RunResult run_scenario(const Scenario& s, const RunOptions& opt = {});

}  // namespace uwbsim
