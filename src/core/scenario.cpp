// compile_scenario: the one place where preferences become a run's model.
#include "uwbsim/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "../errors/persistent_errors.h"
#include "../adversary/adversary.h"
#include "../adversary/peer_check.h"
#include "../estimator/robust.h"
#include "../radio/airtime/airtime.h"
#include "../radio/channel/channel.h"
#include "../radio/peer_link.h"
#include "../radio/tdoa_anchor.h"
#include "uwbsim/error.h"
#include "uwbsim/rng.h"

namespace uwbsim {

const char* engine_name(EngineKind e) {
  switch (e) {
    case EngineKind::kPool: return "pool";
    case EngineKind::kThreads: return "threads";
    case EngineKind::kSerial: return "serial";
  }
  return "?";
}

std::shared_ptr<const Scenario> compile_scenario(const Params& p, const std::string& where) {
  validate_params(p, where);
  auto s = std::make_shared<Scenario>();
  s->prefs = p;
  Params& q = s->prefs;
  const PluginRegistry& reg = plugins();
  const BuildDefaults d = build_defaults();
  if (q.scheme == "default") q.scheme = d.scheme;
  if (q.agent == "default") q.agent = d.agent;
  if (q.controller == "default") q.controller = d.controller;
  auto veh = reg.vehicles.find(q.agent);
  if (veh == reg.vehicles.end()) throw InputError(p.where_of("agent", where), "agent", "'" + q.agent + "' is not compiled in", plugin_names("agents"));
  auto ctl = reg.controllers.find(q.controller);
  if (ctl == reg.controllers.end())
    throw InputError(p.where_of("controller", where), "controller", "'" + q.controller + "' is not compiled in", plugin_names("controllers"));
  auto sch = reg.schemes.find(q.scheme);
  if (sch == reg.schemes.end())
    throw InputError(p.where_of("scheme", where), "scheme", "'" + q.scheme + "' is not compiled in", plugin_names("beacons"));
  const bool joint = sch->second.joint, oracle = q.oracle == "on";
  if ((joint || oracle) && q.agents > kMaxJointAgents) {
    const double mb = 288.0 * q.agents * q.agents / 1e6 * (joint && oracle ? 3 : oracle ? 2 : 1);
    char why[320];
    std::snprintf(why, sizeof why,
                  "%d agents with %s: the joint filter's covariance alone needs %.0f MB and each update costs "
                  "O(agents^2), so a simulated second costs O(agents^3) (README \"Size limits\")",
                  q.agents, joint && oracle ? "scheme=central and oracle=on" : joint ? "scheme=central" : "oracle=on", mb);
    throw InputError(p.where_of("agents", where),
                     "agents", why,
                     "at most " + std::to_string(kMaxJointAgents) + " agents with scheme=central or oracle=on (a decentralised "
                     "scheme with oracle=off has no such limit)");
  }
  s->make_vehicle = veh->second;
  s->make_controller = ctl->second;
  s->scheme = &sch->second;
  auto est = reg.estimators.find(q.estimator);
  if (est == reg.estimators.end())
    throw InputError(p.where_of("estimator", where), "estimator", "'" + q.estimator + "' is not compiled in",
                     plugin_names("estimators"));
  s->estimator = &est->second;

  s->coverage = q.coverage == "limited" ? Coverage::kLimited : Coverage::kFull;
  s->engine = q.engine == "serial" ? EngineKind::kSerial : q.engine == "threads" ? EngineKind::kThreads : EngineKind::kPool;
  s->threads = q.threads;
  s->ranging = q.ranging_hz > 0 && q.agents > 1;

  s->dt_s = q.dt_s();
  s->total_ticks = static_cast<int64_t>(std::llround(q.duration_s * q.sim_hz));
  s->ticks_per_control = q.sim_hz / q.control_hz;
  s->ticks_per_ekf = q.sim_hz / q.ekf_hz;
  s->ticks_per_tdoa_update = q.sim_hz / q.tdoa_update_hz;
  s->ticks_per_log = q.sim_hz / q.log_hz;
  s->flow = q.flow == "on";
  s->ticks_per_flow = q.sim_hz / q.flow_hz;
  s->ticks_per_tof = q.sim_hz / q.tof_hz;
  s->tdoa_frame_ticks = tdoa_frame_ticks(q);
  s->twr_latency_ticks = std::llround(q.twr_latency_ms * 1e-3 * q.sim_hz);
  // With ranging, an epoch is the TWR latency: a reply made from an epoch's requests lands in the next
  // epoch. Without, nothing couples the agents within an epoch, so long epochs change no result.
  s->epoch_ticks = s->ranging ? s->twr_latency_ticks : std::max<int64_t>(50, s->twr_latency_ticks);
  s->twr_period_ticks = s->ranging ? q.sim_hz / q.ranging_hz : 0;

  s->anchor_enabled = parse_disabled_anchors(q, where);
  s->channel = channel::build_channel(q);
  if (errors::ErrorModel::any(q)) s->errors = std::make_shared<const errors::ErrorModel>(q);
  {
    auto r = std::make_shared<RobustSettings>();
    robust_mode_from_name(q.robust, r->mode);  // the choice is validated when set
    r->gate_sigma = q.robust_gate_sigma;
    r->k = q.robust_k > 0 ? q.robust_k : robust_default_k(r->mode);
    r->recovery_after = q.robust_recovery_after;
    if (r->mode == RobustMode::kNlosMap || r->mode == RobustMode::kNlos) {
      // Their prior is the fitted channel (the laws; nlos_map also the obstacles): src/estimator/robust.h.
      if (!s->channel)
        throw InputError(p.where_of("robust", where), "robust", "'" + q.robust + "' needs the fitted laws of channel_file",
                         "channel=fitted, or robust off|gate|huber|cauchy");
      if (r->mode == RobustMode::kNlos) {
        const channel::ChannelLaws& laws = s->channel->laws();
        const int m = laws.find(q.robust_nlos_material);
        if (m < 0)
          throw InputError(p.where_of("robust_nlos_material", where), "robust_nlos_material",
                           "'" + q.robust_nlos_material + "' is not in the channel file", "one of " + laws.names());
        const channel::ErrorLaw& law = laws.materials[static_cast<size_t>(m)].anchor_tag;
        const double mean_m = law.body_mean_m();
        r->nlos_cover_m2 = q.robust_nlos_updates * (mean_m * mean_m + law.body_variance_m2());  // N E[x^2]
      }
    }
    s->robust = r;
  }
  s->broadcast = s->ranging && q.ranging_protocol == "broadcast";
  if (s->broadcast) {
    s->bcast_align = q.bcast_align == "on";
    // The pairwise scheme's joint update needs its bound four-frame exchange with one peer (REQ_A, REQ_B, the
    // responder's Report): a broadcast heard by many cannot carry it (docs/ranging.md); central is one filter.
    if (s->scheme->cross_covariance || s->scheme->joint)
      throw InputError(p.where_of("ranging_protocol", where), "ranging_protocol",
                       "'broadcast' cannot carry scheme '" + q.scheme + "' (its joint update needs a one-to-one exchange: docs/ranging.md)",
                       "ranging_protocol=tdma, or scheme ci (consistent), simple, cu or cicu");
    // A liar, a range offset and a jammer act at the agents' own radios (broadcast_node.cpp); a bystander's
    // replayed or forged frames would need their own air time on the medium, which it does not model.
    if (q.adversary == "replay" || q.adversary == "forge")
      throw InputError(p.where_of("ranging_protocol", where), "ranging_protocol",
                       "'broadcast' has no bystander on its air-time radio (adversary=" + q.adversary + ")",
                       "adversary=off, liar, range_offset or jam, or ranging_protocol=tdma");
    if (q.agents >= static_cast<int>(UWB_SR_NO_ID))
      throw InputError(p.where_of("agents", where), "agents", "more than the broadcast frame's 16-bit ids",
                       "agents < " + std::to_string(UWB_SR_NO_ID) + " with ranging_protocol=broadcast");
    s->airtime_s = airtime::frame_airtime_s(q.airtime_preamble_symbols, q.airtime_data_kbps, airtime::kBroadcastFrameBytes);
    // The back-off's guard is two air times: the simulated radio receives until its frame starts. The drone's
    // radio does not during its TX lead, so deck B's guard (UWB_BCAST_GUARD_US) adds it, and the derived period
    // is the drone's: a period the simulator uses is one deck B can fly (docs/ranging.md).
    s->bcast_guard_s = 2.0 * s->airtime_s;
    const double guard_us = UWB_SR_TX_LEAD_US + 2.0 * s->airtime_s * 1e6;
    s->bcast_period_ms = q.bcast_period_ms != 0 ? q.bcast_period_ms
                                                : uwb_sr_period_ms(static_cast<unsigned>(q.agents),
                                                                   static_cast<uint32_t>(std::ceil(s->airtime_s * 1e6)),
                                                                   static_cast<uint32_t>(std::ceil(guard_us)));
    if (q.bcast_jitter_ms >= s->bcast_period_ms)
      throw InputError(p.where_of("bcast_jitter_ms", where), "bcast_jitter_ms",
                       "not below the derived period of " + std::to_string(s->bcast_period_ms) + " ms (bcast_period_ms = 0, " +
                           std::to_string(q.agents) + " agents)",
                       "0 <= bcast_jitter_ms < " + std::to_string(s->bcast_period_ms) + ", or a bcast_period_ms above it");
  }
  s->adversary = compile_adversary(q, where);
  {
    auto c = std::make_shared<PeerCheckSettings>();
    c->on = q.peer_check == "on";
    c->window = q.peer_check_window;
    c->nis_mean = q.peer_check_nis;
    c->probe_every = q.peer_check_probe;
    c->chi2 = q.peer_check_rule == "chi2";
    if (c->on && c->chi2) {
      // Per test: the false exclusions allowed per hour over the tests an agent makes in an hour, as requester
      // and responder (a union bound: the windows overlap, so the true rate is lower).
      c->alpha = q.peer_check_false_per_h / (3600.0 * 2.0 * std::max(q.ranging_hz, 1e-9));
      c->alpha = std::min(c->alpha, 0.5);
      for (int k = 1; k <= c->window; ++k) c->bound.push_back(chi2_quantile_upper(k, c->alpha));
    }
    s->peer_check = c;
  }
  {
    // The swarm key: provisioned to every member alike (scripts/crazyflie/swarm_config.py on the drones); here
    // drawn from the run seed, so a run is reproducible. A bystander never has it (src/adversary/bystander.h).
    auto a = std::make_shared<PeerAuth>();
    a->on = q.peer_auth == "on";
    uint8_t key[UWB_AUTH_KEY_BYTES];
    for (unsigned i = 0; i < UWB_AUTH_KEY_BYTES; i += 8) {
      const uint64_t w = hash3(q.seed, 0x5EC24u, i);
      for (unsigned b = 0; b < 8; ++b) key[i + b] = static_cast<uint8_t>(w >> (8 * b));
    }
    uwb_auth_key_from_bytes(&a->key, key);
    s->auth = a;
  }
  for (auto& [name, ids] : parse_groups(q, where)) s->groups.push_back({name, ids});

  // Trajectories: loaded once here; agent k's own file beside the shared one takes precedence.
  std::shared_ptr<const Trajectory> shared;
  const int n = q.agents;
  s->agents.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    AgentPlan& a = s->agents[static_cast<size_t>(i)];
    const std::string path = agent_trajectory_path(q.trajectory_file, i);
    if (path == q.trajectory_file) {
      if (!shared) shared = std::make_shared<Trajectory>(load_waypoints(q.trajectory_file));
      a.trajectory = shared;
      if (shared->closed() && q.stagger_agents) a.offset_s = i * shared->period_s() / n;
    } else {
      a.trajectory = std::make_shared<Trajectory>(load_waypoints(path));
    }
  }
  return s;
}

}  // namespace uwbsim
