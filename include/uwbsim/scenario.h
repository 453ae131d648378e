// Scenario: the preferences compiled once into what a run needs (the MuJoCo
// "model"): validated values, choices as enums, plug-ins resolved, trajectories
// loaded, derived rates computed. Immutable: runs, engines and the batch runner
// only ever see `const Scenario&`. Errors found while compiling name the file
// (and line, when the preference came from a file) like the loader's.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "uwbsim/params.h"
#include "uwbsim/plugins.h"
#include "uwbsim/trajectory.h"

namespace uwbsim {

namespace channel {
class Channel;
}
namespace errors {
class ErrorModel;
}
struct RobustSettings;
struct AdversarySettings;
struct PeerCheckSettings;
struct PeerAuth;

enum class Coverage { kFull, kLimited };
enum class EngineKind { kPool, kThreads, kSerial };

const char* engine_name(EngineKind e);

struct AgentGroup {
  std::string name;
  std::vector<int> ids;
};

/// Where agent k flies: its trajectory (shared by all agents that use the default file) and time offset.
struct AgentPlan {
  std::shared_ptr<const Trajectory> trajectory;
  double offset_s = 0;
};

/// The most agents one joint filter takes (scheme=central, oracle=on: the centralised EKF and the
/// PCRB over the stacked states). Its covariance is (6n)^2 doubles (288 n^2 bytes: 19 MB at 256,
/// 4.8 GB at 4,096, one per filter) and every update costs O(n^2), so a simulated second costs
/// O(n^3): measured 17 s per simulated second at n = 128 (README "Size limits"). Beyond it the
/// scenario is refused (exit 2) instead of running for hours or ending in std::bad_alloc.
constexpr int kMaxJointAgents = 256;

struct Scenario {
  Params prefs;  // validated; plug-in choices resolved ("default" replaced by the build flag's name)
  Coverage coverage = Coverage::kLimited;
  EngineKind engine = EngineKind::kPool;
  int threads = 1;  // workers of the pool engine (preference `threads`, 0 = the machine's cores)

  const SchemePlugin* scheme = nullptr;  // the resolved scheme plug-in (also when ranging is off)
  const EstimatorPlugin* estimator = nullptr;  // the agents' estimator (src/estimators/<name>/)
  VehicleFactory make_vehicle;
  ControllerFactory make_controller;
  bool ranging = false;  // ranging_hz > 0 and n > 1
  bool broadcast = false;  // ranging with ranging_protocol = broadcast (issue 23): src/radio/airtime/
  double airtime_s = 0;    // air time of a full broadcast frame (src/radio/airtime/airtime.h)
  int bcast_period_ms = 0; // the period: bcast_period_ms, or uwb_sr_period_ms of the swarm when that is 0
  double bcast_guard_s = 0;  // the adaptive back-off's guard: two air times (deck B adds its TX lead)
  bool bcast_align = false;  // bcast_align = on: ranges fused against the estimates of their instant

  double dt_s = 0;
  int64_t total_ticks = 0;
  int ticks_per_control = 0, ticks_per_ekf = 0, ticks_per_tdoa_update = 0, ticks_per_log = 0;
  bool flow = false;                            // Flowdeck v2 on every agent (issue 15)
  int ticks_per_flow = 0, ticks_per_tof = 0;    // its PMW3901 frame and VL53L1x reading periods
  int64_t tdoa_frame_ticks = 0;   // one TDMA frame: the longest gap between the two packets of a TDOA pair
  int64_t twr_latency_ticks = 0;  // TWR exchange -> EKF update
  int64_t epoch_ticks = 0;        // lockstep epoch of the engines (see src/engine/README.md)
  double twr_period_ticks = 0;    // sim_hz / ranging_hz

  std::vector<bool> anchor_enabled;
  std::vector<AgentGroup> groups;
  std::vector<AgentPlan> agents;  // one per agent

  std::shared_ptr<const channel::Channel> channel;  // the UWB channel (SPEC 3.6); null when channel=off
  std::shared_ptr<const RobustSettings> robust;     // robust updates (src/estimator/robust.h); mode off by default
  std::shared_ptr<const errors::ErrorModel> errors;  // errors that persist (issue 20); null when all are off
  std::shared_ptr<const AdversarySettings> adversary;  // the attack (src/adversary/adversary.h); off by default
  std::shared_ptr<const PeerCheckSettings> peer_check;  // the per-peer test (src/adversary/peer_check.h); off by default
  std::shared_ptr<const PeerAuth> auth;                 // peer-frame MAC and counter (src/radio/peer_link.h); on by default

  int n_agents() const { return prefs.agents; }
  int n_anchors() const { return static_cast<int>(prefs.anchors.size()); }
  bool limited() const { return coverage == Coverage::kLimited; }
  const std::string& scheme_name() const { return prefs.scheme; }
};

/// Validates `p` (`where` names its origin for messages) and compiles it. Throws InputError.
std::shared_ptr<const Scenario> compile_scenario(const Params& p, const std::string& where);

}  // namespace uwbsim
