// The estimator seam (issue 21; shared/DESIGN.md "One estimator seam"). Everything an agent's
// estimator consumes at one EKF tick is one value, EstimatorInput, made by the agent's sense stage
// (src/agent/agent.cpp); nothing else reaches a filter. Every engine runs one loop per tick,
// sense all -> estimate -> act all (src/agent/swarm_step.cpp), so the flight log is these records
// written, the replay these records read back, and the oracle the joint filter on the same records.
//
// An implementation is a plug-in folder src/estimators/<name>/ (chosen by `--set estimator=<name>`;
// uwbsim, the project's EKF, is the default). It provides:
//   1. a class deriving from AgentEstimator (one object per agent, owning all of that agent's filter
//      state, stepped only from that agent's task: no globals, no shared scratch):
//        step(in, books)   one EKF tick on `in`, in the order predict (in.dt_s > 0), TDOA (in.tdoa),
//                          flow (in.flow), every TWR item of in.twr in order; count every outcome in
//                          books.counts (applied / rejected / skipped / dropped: never silent) and,
//                          when books.events is set, push one MeasurementEvent per TDOA/TWR input;
//        estimate()        the [px, py, vx, vy, bx, by] mean and 6x6 covariance (an Ekf value) that
//                          the controller, the dynamic anchor, the metrics and the logs read; valid
//                          from construction on (the agent publishes it before the first step);
//        the three pairwise hooks below, when it supports scheme=pairwise (others refuse it at
//                          construction with an InputError naming `estimator`);
//   2. `void uwbsim_register_estimator_<name>(PluginRegistry& r)` adding an EstimatorPlugin
//      {name, what, make} to r.estimators. CMake globs the folders under src/estimators/ and
//      generates the call, so nothing in the core names an implementation. A folder with its own
//      CMakeLists.txt (one that builds foreign code, e.g. crazyflie/) is not globbed: it builds its
//      library and registers with
//        set_property(GLOBAL APPEND PROPERTY UWBSIM_PART_PLUGINS "estimator|<name>|<library>")
//      (the root CMakeLists.txt, "Plug-ins").
// `make(s, agent, start)` builds agent `agent`'s estimator from the scenario (immutable) and the
// agent's initial estimate `start` (the same draws whatever the implementation).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "../adversary/peer_check.h"
#include "../radio/tdoa_measurement.h"
#include "../radio/twr_measurement.h"
#include "../sensors/flow.h"
#include "uwbsim/ekf.h"
#include "uwbsim/plugins.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"
#include "uwbsim/vehicle.h"

namespace uwbsim {

/// What one agent's estimator consumes at one EKF tick.
struct EstimatorInput {
  int64_t tick = 0;
  int agent = 0;
  double ax_mps2 = 0, ay_mps2 = 0;  // mean accelerometer reading over the dt_s since the last EKF tick
  double dt_s = 0;                  // 0: no prediction at this tick (t = 0)
  bool tdoa = false;                // the freshest TDOA pair, at the TDOA update slots
  TdoaPair tdoa_pair;
  std::vector<TwrDelivery> twr;  // the TWR items that arrived since the last EKF tick, (tick, sender) order
  bool flow = false;             // a Flowdeck frame waits (flow = on), with the latest ToF height
  FlowReading flow_frame;
  bool tof_valid = false;
  double tof_height_m = 0;
  // The vehicle's true state at the tick: never fused by the project's filters; read by the metrics,
  // the oracle's bound and the flight log, and by implementations that lift the 2-D world to what a
  // drone's IMU senses (attitude, acceleration).
  Kinematics truth;
};

/// Where a step reports what it did (the agent's books).
struct EstimatorBooks {
  AgentResult& counts;                     // update counters of this agent
  PeerCheckState& check;                   // the per-peer consistency test (peer_check = on)
  std::vector<MeasurementEvent>* events;   // null: not recorded
  int last_peer = -1;                      // out: the peer of the latest applied TWR update
};

/// The initial estimate of an agent (drawn once by agent_init, whatever the implementation).
struct EstimatorStart {
  double x_m = 0, y_m = 0, vx_mps = 0, vy_mps = 0;
  double sigma_pos_m = 0, sigma_vel_mps = 0, sigma_bias_mps2 = 0;
};

/// Why a pairwise exchange ended without a report, from the requester's side.
enum class NoReply { kNotApplied, kMaybeApplied };

class AgentEstimator {
 public:
  virtual ~AgentEstimator() = default;
  /// One EKF tick (see the header comment for the order and the books).
  virtual void step(const EstimatorInput& in, EstimatorBooks& books) = 0;
  /// The [p, v, b] mean and covariance that controllers and observers read.
  virtual const Ekf& estimate() const = 0;

  // Pairwise hooks (scheme=pairwise, SPEC 5.2: both ends of an exchange update). The defaults are
  // for a scheme without them: the request goes out as it is and no half is applied.
  /// Requester, in the act stage of the request tick: the scheme's frames into `req`. False: send nothing.
  virtual bool begin_request(TwrRequest& req) {
    (void)req;
    return true;
  }
  /// Responder, in the serial estimate stage after the epoch: its half of the exchange for request `r`,
  /// which its dynamic anchor answered with `d` (why = kNone) or refused (`why`). Returns the refusal
  /// the requester sees; `requester_aborts` gets how the requester's exchange ends when refused.
  virtual TwrRefusal respond(const TwrRequest& r, TwrRefusal why, TwrDelivery& d, EstimatorBooks& books,
                             NoReply& requester_aborts) {
    (void)r, (void)d, (void)books, (void)requester_aborts;
    return why;
  }
  /// Requester: its exchange got no report (refused, lost, excluded); called in the same serial stage.
  virtual void no_reply(NoReply how) { (void)how; }
};

}  // namespace uwbsim
