// The adversary model (SPEC 5.4, issue 24, docs/security.md): what a faulty or hostile peer, a
// bystander with a radio, or a physical-layer attacker does to the inter-agent exchange. Compiled
// once from the preferences adversary* (immutable); the hooks below are called from the radio path
// (src/radio/twr_measurement.cpp, src/beacons/pairwise/pairwise_link.cpp, src/engine/world.cpp; on broadcast
// swarm ranging liar, range_offset and jam in src/radio/airtime/broadcast_node.cpp) and change
// nothing when adversary = off.
//   liar          agents of adversary_agents report a false position (offset_m along angle_deg,
//                 growing by drift_mps per second after start_s) and/or a false covariance
//                 (var_m2 on both axes, no correlation; 0 = their true covariance) in every frame
//                 they send: the v1 Final and, for pairwise, the Poll (REQ_A) and the Report.
//   range_offset  every range measured on a link with an agent of adversary_agents at either end
//                 is longer by offset_m (shorter when negative; never below 0): what an
//                 early-detect/late-commit attacker does and a DW1000 cannot see.
//   jam           every exchange with an agent of adversary_agents at either end is lost with
//                 probability jam_loss (counted as twr_lost).
//   replay        a bystander records the v1 Finals sent by agents of adversary_agents and
//                 resends each to its destination delay_s later, rate_hz per victim at most;
//                 with pairwise their v2 frames (Reports into live exchanges, requests; bystander.h).
//   forge         a bystander sends v1 Finals in the name of agents of adversary_agents, without the
//                 swarm key: the impersonated agent's last broadcast estimate moved by offset_m,
//                 var_m2 (or 1e-4 m^2 when 0) and the range the victim would expect from that
//                 agent's true estimate, rate_hz per victim; with pairwise, Reports and requests.
// All draws come from the adversary's own stream (Purpose::kAdversary), so an attack changes
// nothing else's randomness.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "uwbsim/params.h"

namespace uwbsim {

enum class AdversaryMode { kOff, kLiar, kReplay, kForge, kRangeOffset, kJam };

struct AdversarySettings {
  AdversaryMode mode = AdversaryMode::kOff;
  std::vector<bool> is_adversary;   // per agent (liar, range_offset, jam) or impersonated (replay, forge)
  std::vector<int> ids;             // the same, as a sorted list
  double offset_m = 0, var_m2 = 0, angle_rad = 0, drift_mps = 0;
  int64_t start_tick = 0;
  double jam_loss = 0;
  double rate_hz = 0;
  int64_t delay_ticks = 0;
  int64_t sim_hz = 1;

  bool on() const { return mode != AdversaryMode::kOff; }
  bool involves(int agent) const {
    return agent >= 0 && static_cast<size_t>(agent) < is_adversary.size() && is_adversary[static_cast<size_t>(agent)];
  }
  bool active(int64_t tick) const { return tick >= start_tick; }
  /// liar: the false offset (metres, x and y) at tick t (zero before start_s).
  void lie_offset(int64_t tick, double& dx_m, double& dy_m) const;
  /// liar: what a lying agent sends instead of its estimate (x, y) and covariance at tick t.
  void lie(int64_t tick, double& x_m, double& y_m, double& pxx, double& pxy, double& pyy) const;
  /// liar: true if agent `sender` lies at tick t.
  bool lies(int sender, int64_t tick) const { return mode == AdversaryMode::kLiar && involves(sender) && active(tick); }
  /// range_offset: the physical range of a link between a and b measured at tick t.
  double range_m(int a, int b, int64_t tick, double range_m) const;
  /// jam: true if an exchange between a and b at tick t is exposed to the jammer.
  bool jams(int a, int b, int64_t tick) const {
    return mode == AdversaryMode::kJam && active(tick) && (involves(a) || involves(b));
  }
};

/// Parses and checks the adversary preferences of `p` (InputError naming the key: adversary_agents
/// must name existing agents, at least one, not all for liar/range_offset/jam; start before the end).
std::shared_ptr<const AdversarySettings> compile_adversary(const Params& p, const std::string& where);

const char* adversary_mode_name(AdversaryMode m);

}  // namespace uwbsim
