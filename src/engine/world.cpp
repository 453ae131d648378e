#include "world.h"

#include <algorithm>
#include <cmath>

#include "uwbsim/geometry.h"
#include <cstring>

#include "uwbsim/error.h"
#include "../beacons/dynamic_anchor/peer_link.h"
#include "uwbsim/measurement.h"

namespace uwbsim {
namespace {

constexpr uint64_t kDynamicAnchorEntity = 1000;  // dynamic anchor j's streams use entity 1000 + j

bool in_zone(const Params& p, double x, double y) {
  return p.limited() && std::fabs(x - p.zone_center_x_m) < 0.5 * p.zone_size_x_m &&
         std::fabs(y - p.zone_center_y_m) < 0.5 * p.zone_size_y_m;
}

// FNV-1a over the 8 bytes of a word, least significant first: the trace hash of SPEC 8.
void hash_word(uint64_t& h, uint64_t bits) {
  for (int b = 0; b < 8; ++b) {
    h ^= (bits >> (8 * b)) & 0xFFu;
    h *= 1099511628211ULL;
  }
}

void hash_doubles(uint64_t& h, const double* v, int n) {
  for (int k = 0; k < n; ++k) {
    uint64_t bits;
    std::memcpy(&bits, &v[k], sizeof bits);
    hash_word(h, bits);
  }
}

int parity(int64_t k) { return static_cast<int>(k & 1); }

void merge_static(World& w, int par) {
  std::vector<AnchorPacket>& m = w.static_merged[par];
  m.clear();
  for (size_t j = 0; j < w.P.anchors.size(); ++j) m.insert(m.end(), w.static_out[par][j].begin(), w.static_out[par][j].end());
  std::sort(m.begin(), m.end(),
            [](const AnchorPacket& x, const AnchorPacket& y) { return x.tick != y.tick ? x.tick < y.tick : x.anchor < y.anchor; });
}

}  // namespace

World::World(const Params& p) : P(p) {}

std::unique_ptr<World> make_world(const Params& p, bool logging) {
  auto w = std::make_unique<World>(p);
  const PluginRegistry& reg = plugins();
  auto veh = reg.vehicles.find(p.resolved_agent);
  auto ctl = reg.controllers.find(p.resolved_controller);
  if (veh == reg.vehicles.end()) throw InputError("preferences", "agent", "'" + p.resolved_agent + "' is not compiled in", "a plug-in under src/agents/");
  if (ctl == reg.controllers.end())
    throw InputError("preferences", "controller", "'" + p.resolved_controller + "' is not compiled in", "a plug-in under src/controllers/");
  const int n = p.agents;
  w->ranging = p.ranging_hz > 0 && n > 1;
  if (w->ranging) {
    auto s = reg.schemes.find(p.resolved_scheme);
    if (s == reg.schemes.end())
      throw InputError("preferences", "scheme", "'" + p.resolved_scheme + "' is not compiled in", "a plug-in under src/beacons/");
    w->scheme = s->second;
    w->scheme_uses_covariance = p.resolved_scheme != "simple";  // simple exchanges only range and estimate
  }
  w->logging = logging;
  w->total_ticks = p.total_ticks();
  w->twr_latency_ticks = std::llround(p.twr_latency_ms * 1e-3 * p.sim_hz);
  // Without ranging nothing couples the agents within an epoch, so long epochs change no result.
  w->epoch_ticks = w->ranging ? w->twr_latency_ticks / 2 : std::max<int64_t>(50, w->twr_latency_ticks / 2);
  w->q = EkfNoise::from(p);

  std::shared_ptr<const Trajectory> shared;
  auto shared_traj = [&]() {
    if (!shared) shared = std::make_shared<Trajectory>(load_waypoints(p.trajectory_file));
    return shared;
  };
  w->agents.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    AgentSim& a = w->agents[static_cast<size_t>(i)];
    a.id = i;
    a.vehicle = veh->second(p);
    a.controller = ctl->second(p);
    const std::string path = agent_trajectory_path(p.trajectory_file, i);
    if (path == p.trajectory_file) {
      a.trajectory = shared_traj();
      if (a.trajectory->closed() && p.stagger_agents) a.traj_offset_s = i * a.trajectory->period_s() / n;
    } else {
      a.trajectory = std::make_shared<Trajectory>(load_waypoints(path));
    }
    const uint64_t id = static_cast<uint64_t>(i);
    a.rng_accel = Rng(p.seed, id, Purpose::kAccelNoise);
    a.rng_torque = Rng(p.seed, id, Purpose::kTorqueNoise);
    a.rng_tdoa = Rng(p.seed, id, Purpose::kTdoaNoise);
    Rng bias(p.seed, id, Purpose::kAccelBias);
    a.bias_x = bias.normal(p.accel_bias_sigma_mps2);
    a.bias_y = bias.normal(p.accel_bias_sigma_mps2);
    a.rng_bias_walk = bias;
    const TrajSample s0 = a.trajectory->sample(a.traj_offset_s);
    a.setpoint = s0;
    a.vehicle->reset(s0.x_m, s0.y_m, s0.vx_mps, s0.vy_mps);
    Rng init(p.seed, id, Purpose::kInitError);
    const double ex = init.normal(p.ekf_init_sigma_pos_m), ey = init.normal(p.ekf_init_sigma_pos_m);
    const double evx = init.normal(p.ekf_init_sigma_vel_mps), evy = init.normal(p.ekf_init_sigma_vel_mps);
    a.controller->estimator().init(s0.x_m + ex, s0.y_m + ey, s0.vx_mps + evx, s0.vy_mps + evy, p.ekf_init_sigma_pos_m,
                                   p.ekf_init_sigma_vel_mps, p.ekf_accel_bias_sigma_mps2);
    a.res.id = i;
    if (w->ranging) {
      const double period = p.sim_hz / p.ranging_hz;
      a.next_request_tick = period * (static_cast<double>(i) / n);  // spread the agents over one period
      a.rr_next = (i + 1) % n;
    }
  }
  w->dyn.resize(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    w->dyn[static_cast<size_t>(j)].id = j;
    w->dyn[static_cast<size_t>(j)].rng_twr = Rng(p.seed, kDynamicAnchorEntity + static_cast<uint64_t>(j), Purpose::kTwrNoise);
  }
  for (int par = 0; par < 2; ++par) {
    w->pubs[par].assign(static_cast<size_t>(n), {});
    w->requests[par].assign(static_cast<size_t>(n), {});
    w->inbox[par].assign(static_cast<size_t>(n), std::vector<std::vector<TwrDelivery>>(static_cast<size_t>(n)));
  }
  // Epoch 0's static packets exist before the first step.
  for (int j = 0; j < static_cast<int>(p.anchors.size()); ++j)
    tdoa_anchor_packets(p, j, 0, std::min(w->epoch_ticks, w->total_ticks), w->static_out[0][j], w->anchor_tdma[j]);
  merge_static(*w, 0);
  return w;
}

void end_of_epoch(World& w, int64_t k) { merge_static(w, parity(k + 1)); }

void static_anchor_step(World& w, int j, int64_t k) {
  auto& out = w.static_out[parity(k + 1)][j];
  out.clear();
  const int64_t t0 = (k + 1) * w.epoch_ticks, t1 = std::min(t0 + w.epoch_ticks, w.total_ticks);
  if (t0 < t1) tdoa_anchor_packets(w.P, j, t0, t1, out, w.anchor_tdma[j]);
}

void dynamic_anchor_step(World& w, int j, int64_t k) {
  const Params& p = w.P;
  const int n = p.agents;
  const int par_in = parity(k - 1), par_out = parity(k + 1);
  for (int i = 0; i < n; ++i) {
    auto& box = w.inbox[par_out][static_cast<size_t>(i)][static_cast<size_t>(j)];
    if (!box.empty()) box.clear();
  }
  if (!w.ranging || k < 1) return;
  DynamicAnchorSim& d = w.dyn[static_cast<size_t>(j)];
  const int64_t t_epoch0 = (k - 1) * w.epoch_ticks;
  const auto& pubs = w.pubs[par_in][static_cast<size_t>(j)];
  // Token bucket for the budget/n packets per second of one dynamic anchor: it holds one second
  // of budget, so no one-second window carries more than the budget plus the bucket's start.
  const double rate_per_tick = p.radio_budget_pps / n / p.sim_hz;
  const double bucket = std::max(1.0, rate_per_tick * p.sim_hz);
  // Requests to j in (tick, requester) order, so the noise stream is consumed deterministically.
  std::vector<TwrRequest>& reqs = d.scratch_requests;
  reqs.clear();
  for (int i = 0; i < n; ++i)
    for (const TwrRequest& r : w.requests[par_in][static_cast<size_t>(i)])
      if (r.to == j) reqs.push_back(r);
  std::sort(reqs.begin(), reqs.end(),
            [](const TwrRequest& a, const TwrRequest& b) { return a.tick != b.tick ? a.tick < b.tick : a.from < b.from; });
  for (const TwrRequest& r : reqs) {
    d.tokens = std::min(bucket, d.tokens + rate_per_tick * static_cast<double>(r.tick - d.last_tick));
    d.last_tick = r.tick;
    if (d.tokens < 1.0) continue;  // over the per-anchor packet budget: no reply
    const AgentPub& s = pubs[static_cast<size_t>(r.tick - t_epoch0)];
    const double dist = distance_m(r.true_x_m - s.true_x_m, r.true_y_m - s.true_y_m);
    if (p.twr_range_m > 0 && dist > p.twr_range_m) continue;  // out of radio range: the exchange fails
    d.tokens -= 1.0;
    TwrDelivery del{};
    del.deliver_tick = r.tick + w.twr_latency_ticks;
    del.sender = j;
    del.range_m = dist + d.rng_twr.normal(p.sigma_twr_m);
    PeerState peer{};
    if (!peer_link_transfer(static_cast<uint8_t>(j), static_cast<uint8_t>(r.from), d.seq++, w.scheme_uses_covariance,
                            {s.est_x_m, s.est_y_m, s.pxx, s.pxy, s.pyy}, peer))
      continue;
    del.peer_x_m = peer.x_m;
    del.peer_y_m = peer.y_m;
    del.peer_pxx = peer.pxx;
    del.peer_pxy = peer.pxy;
    del.peer_pyy = peer.pyy;
    w.inbox[par_out][static_cast<size_t>(r.from)][static_cast<size_t>(j)].push_back(del);
  }
}

namespace {

void receive_anchor_packet(World& w, AgentSim& a, const AnchorPacket& pk, int64_t t) {
  const Params& p = w.P;
  const Kinematics& k = a.vehicle->kin();
  if (in_zone(p, k.x_m, k.y_m)) return;
  const Point2& aj = p.anchors[static_cast<size_t>(pk.anchor)];
  const double rj = distance_m(k.x_m - aj.x_m, k.y_m - aj.y_m);
  if (p.anchor_range_m > 0 && rj > p.anchor_range_m) return;
  // A TDOA needs the previous packet of the same frame window: d_ij = |p - a_j| - |p - a_i| + n.
  if (a.last_anchor >= 0 && a.last_anchor != pk.anchor && t - a.last_anchor_tick <= tdoa_frame_ticks(p)) {
    const Point2& ai = p.anchors[static_cast<size_t>(a.last_anchor)];
    const double ri = distance_m(k.x_m - ai.x_m, k.y_m - ai.y_m);
    a.tdoa_i = a.last_anchor;
    a.tdoa_j = pk.anchor;
    a.tdoa_d = rj - ri + a.rng_tdoa.normal(p.sigma_tdoa_m);
    a.tdoa_pending = true;
  }
  a.last_anchor = pk.anchor;
  a.last_anchor_tick = t;
}

void apply_twr(World& w, AgentSim& a, const TwrDelivery& d, int64_t t) {
  Ekf& ekf = a.controller->estimator();
  RangeInput in{d.range_m,   w.P.ekf_sigma_twr_m, ekf.px(),   ekf.py(),   ekf.pxx(),  ekf.pxy(),
                ekf.pyy(),   d.peer_x_m,          d.peer_y_m, d.peer_pxx, d.peer_pxy, d.peer_pyy};
  double z = 0, r = 0;
  if (!w.scheme(in, z, r)) {
    ++a.res.twr_skipped;
    if (w.record_events) a.events.push_back({t, MeasurementEvent::kTwr, a.id, d.sender, a.id, d.range_m, 0.0, false});
    return;
  }
  const bool ok = mm_twr_update(ekf, d.peer_x_m, d.peer_y_m, z, r, w.P.gate_sigma) == UpdateOutcome::kApplied;
  if (ok) {
    ++a.res.twr_applied;
    a.last_peer = d.sender;
  } else {
    ++a.res.twr_rejected;
  }
  if (w.record_events) a.events.push_back({t, MeasurementEvent::kTwr, a.id, d.sender, a.id, z, r, ok});
}

}  // namespace

void agent_step(World& w, int i, int64_t k) {
  const Params& p = w.P;
  AgentSim& a = w.agents[static_cast<size_t>(i)];
  const int par = parity(k);
  const int64_t t0 = k * w.epoch_ticks, t1 = std::min(t0 + w.epoch_ticks, w.total_ticks);
  const double dt = p.dt_s();
  Ekf& ekf = a.controller->estimator();

  // Radio input of this epoch, merged in (tick, sender) order.
  const std::vector<AnchorPacket>& pk = w.static_merged[par];
  std::vector<TwrDelivery>& del = a.scratch_deliveries;
  del.clear();
  if (w.ranging) {
    for (int j = 0; j < p.agents; ++j) {
      const auto& box = w.inbox[par][static_cast<size_t>(i)][static_cast<size_t>(j)];
      del.insert(del.end(), box.begin(), box.end());
    }
    std::sort(del.begin(), del.end(), [](const TwrDelivery& x, const TwrDelivery& y) {
      return x.deliver_tick != y.deliver_tick ? x.deliver_tick < y.deliver_tick : x.sender < y.sender;
    });
  }
  std::vector<AgentPub>& pubs = w.pubs[par][static_cast<size_t>(i)];
  std::vector<TwrRequest>& requests = w.requests[par][static_cast<size_t>(i)];
  pubs.clear();
  requests.clear();
  a.last_peer = -1;
  size_t ip = 0, id = 0;
  for (int64_t t = t0; t < t1; ++t) {
    while (ip < pk.size() && pk[ip].tick == t) receive_anchor_packet(w, a, pk[ip++], t);
    while (id < del.size() && del[id].deliver_tick == t) a.twr_pending.push_back(del[id++]);

    if (t % p.ticks_per_ekf == 0) {
      if (t > 0 && a.acc_n > 0) ekf.predict(a.acc_sum_x / a.acc_n, a.acc_sum_y / a.acc_n, a.acc_n * dt, w.q);
      a.acc_sum_x = a.acc_sum_y = 0;
      a.acc_n = 0;
      if (a.tdoa_pending && t % p.ticks_per_tdoa_update == 0) {
        const Point2& ai = p.anchors[static_cast<size_t>(a.tdoa_i)];
        const Point2& aj = p.anchors[static_cast<size_t>(a.tdoa_j)];
        const bool ok = mm_tdoa_update(ekf, ai.x_m, ai.y_m, aj.x_m, aj.y_m, a.tdoa_d, p.ekf_sigma_tdoa_m,
                                       p.gate_sigma) == UpdateOutcome::kApplied;
        ++(ok ? a.res.tdoa_applied : a.res.tdoa_rejected);
        if (w.record_events)
          a.events.push_back({t, MeasurementEvent::kTdoa, i, a.tdoa_i, a.tdoa_j, a.tdoa_d,
                              p.ekf_sigma_tdoa_m * p.ekf_sigma_tdoa_m, ok});
        a.tdoa_pending = false;
      }
      for (const TwrDelivery& d : a.twr_pending) apply_twr(w, a, d, t);
      a.twr_pending.clear();
      // Metrics (SPEC 6): e = p - p_hat, NEES with the 2x2 position block.
      const Kinematics& kin = a.vehicle->kin();
      const double ex = kin.x_m - ekf.px(), ey = kin.y_m - ekf.py();
      const double pxx = ekf.pxx(), pxy = ekf.pxy(), pyy = ekf.pyy();
      const double det = pxx * pyy - pxy * pxy;
      a.sum_e2 += ex * ex + ey * ey;
      a.sum_nees += (pyy * ex * ex - 2 * pxy * ex * ey + pxx * ey * ey) / det;
      ++a.res.samples;
      const double tr[4] = {kin.x_m, kin.y_m, ekf.px(), ekf.py()};
      hash_doubles(a.trace, tr, 4);
      if (w.logging && t % p.ticks_per_log == 0) {
        a.log_rows.push_back({t, i, kin.x_m, kin.y_m, ekf.px(), ekf.py(), a.setpoint.x_m, a.setpoint.y_m, pxx, pxy, pyy,
                              ekf.vx(), ekf.vy(), ekf.bx(), ekf.by(), in_zone(p, kin.x_m, kin.y_m) ? 1 : 0});
      }
    }

    if (w.ranging) {
      const Kinematics& kin = a.vehicle->kin();
      pubs.push_back({kin.x_m, kin.y_m, ekf.px(), ekf.py(), ekf.pxx(), ekf.pxy(), ekf.pyy()});
      if (static_cast<double>(t) >= a.next_request_tick) {
        a.next_request_tick += p.sim_hz / p.ranging_hz;
        requests.push_back({t, i, a.rr_next, kin.x_m, kin.y_m});
        a.rr_next = (a.rr_next + 1) % p.agents;
        if (a.rr_next == i) a.rr_next = (a.rr_next + 1) % p.agents;
      }
    }

    if (t % p.ticks_per_control == 0) {
      a.setpoint = a.trajectory->sample(t * dt + a.traj_offset_s);
      a.controller->command(a.setpoint, p.ticks_per_control * dt, a.ax_cmd, a.ay_cmd);
    }

    a.vehicle->step(a.ax_cmd, a.ay_cmd, a.rng_torque);
    const Kinematics& kin = a.vehicle->kin();
    if (p.accel_bias_walk_mps2_sqrt_s > 0) {
      const double s = p.accel_bias_walk_mps2_sqrt_s * std::sqrt(dt);
      a.bias_x += a.rng_bias_walk.normal(s);
      a.bias_y += a.rng_bias_walk.normal(s);
    }
    a.acc_sum_x += kin.ax_mps2 + a.bias_x + a.rng_accel.normal(p.accel_noise_sigma_mps2);
    a.acc_sum_y += kin.ay_mps2 + a.bias_y + a.rng_accel.normal(p.accel_noise_sigma_mps2);
    ++a.acc_n;
  }
}

RunResult finish_results(const World& w) {
  const Params& p = w.P;
  RunResult r;
  r.agents = p.agents;
  r.scheme = p.resolved_scheme;
  r.coverage = p.coverage;
  r.engine = p.engine;
  r.ranging_hz = p.ranging_hz;
  r.seed = p.seed;
  r.sim_time_s = static_cast<double>(w.total_ticks) / p.sim_hz;
  double e2 = 0, nees = 0;
  int64_t n = 0;
  uint64_t h = kFnvOffset;
  for (const AgentSim& a : w.agents) {
    AgentResult ar = a.res;
    ar.rmse_m = ar.samples ? std::sqrt(a.sum_e2 / ar.samples) : 0;
    ar.nees = ar.samples ? a.sum_nees / ar.samples : 0;
    e2 += a.sum_e2;
    nees += a.sum_nees;
    n += ar.samples;
    r.rejected_updates += ar.tdoa_rejected + ar.twr_rejected;
    hash_word(h, a.trace);  // fold the per-agent trace hashes in id order
    r.per_agent.push_back(ar);
  }
  r.rmse_m = n ? std::sqrt(e2 / n) : 0;
  r.nees = n ? nees / n : 0;
  for (const Params::Group& g : p.agent_groups) {
    double ge2 = 0, gnees = 0;
    int64_t gn = 0;
    for (int id : g.ids) {
      const AgentSim& a = w.agents[static_cast<size_t>(id)];
      ge2 += a.sum_e2;
      gnees += a.sum_nees;
      gn += a.res.samples;
    }
    r.groups.push_back({g.name, g.ids, gn ? std::sqrt(ge2 / gn) : 0, gn ? gnees / gn : 0});
  }
  r.trace_hash = h;
  return r;
}

namespace {
// Moves every agent's buffered items (member `field`) into one vector sorted by (tick, agent):
// each agent's own items are already in tick order, so a stable sort by tick and agent suffices.
template <typename T, typename Key>
std::vector<T> gather(World& w, std::vector<T> AgentSim::*field, Key agent_of) {
  std::vector<T> out;
  for (AgentSim& a : w.agents) {
    auto& v = a.*field;
    out.insert(out.end(), v.begin(), v.end());
    v.clear();
  }
  std::stable_sort(out.begin(), out.end(), [&](const T& x, const T& y) {
    return x.tick != y.tick ? x.tick < y.tick : agent_of(x) < agent_of(y);
  });
  return out;
}
}  // namespace

std::vector<LogRow> take_log_rows(World& w) {
  return gather(w, &AgentSim::log_rows, [](const LogRow& r) { return r.id; });
}

std::vector<AgentView> agent_views(const World& w) {
  std::vector<AgentView> v;
  for (const AgentSim& a : w.agents) {
    const Kinematics& k = a.vehicle->kin();
    const Ekf& e = a.controller->estimator();
    v.push_back({a.id, k.x_m, k.y_m, e.px(), e.py(), a.setpoint.x_m, a.setpoint.y_m, e.pxx(), e.pxy(), e.pyy(), k.vx_mps,
                 k.vy_mps, e.vx(), e.vy(), a.last_peer});
  }
  return v;
}

std::vector<MeasurementEvent> take_events(World& w) {
  return gather(w, &AgentSim::events, [](const MeasurementEvent& e) { return e.receiver; });
}

}  // namespace uwbsim
