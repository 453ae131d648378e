// Centralised EKF scheme (SPEC 5.1): registration, and the tick-interleaved step of a central run.
// Each agent's own steps (radio input, accelerometer, control, vehicle) are agent_step's own pieces
// (agent_radio_input, agent_act, agent_sample in src/agent/agent.cpp); what differs is that the EKF work
// of a tick goes to the one joint filter, and each agent's Ekf holds the view of its block that its
// controller, its dynamic anchor and the metrics read.
#include <algorithm>
#include <cmath>

#include "../../adversary/peer_check.h"
#include "central_step.h"
#include "uwbsim/error.h"
#include "uwbsim/measurement.h"

namespace uwbsim {

void uwbsim_register_beacon_central(PluginRegistry& r) {
  SchemePlugin s;
  s.name = "central";
  s.what = "one joint EKF over all agents, every range one update of both blocks (the optimum, SPEC 5.1)";
  s.peer_covariance = false;
  s.joint = true;
  // Never called in a central run (the joint filter takes the range itself); a plain range if it were.
  s.range_update = [](const RangeInput& in, double& z_m, double& r_m2) {
    z_m = in.range_m;
    r_m2 = in.sigma_twr_m * in.sigma_twr_m;
    return true;
  };
  r.schemes[s.name] = std::move(s);
}

std::unique_ptr<CentralEkf> make_joint_filter(const Scenario& s, const std::vector<AgentSim>& agents) {
  if (s.flow)  // the joint filter fuses accelerometer, TDOA and TWR only
    throw InputError("preferences", "flow", "scheme=central does not fuse the Flowdeck", "flow=off with scheme=central");
  auto f = std::make_unique<CentralEkf>(s.n_agents());
  for (int i = 0; i < s.n_agents(); ++i) {
    const Ekf& e = agents[static_cast<size_t>(i)].ekf;
    f->init_agent(i, e.px(), e.py(), e.vx(), e.vy(), std::sqrt(e.P()(0, 0)), std::sqrt(e.P()(2, 2)),
                  std::sqrt(e.P()(4, 4)));
  }
  return f;
}

void central_step(World& w, int64_t k) {
  const Scenario& s = w.S;
  const Params& p = s.prefs;
  const EpochInput& in = w.input;
  CentralEkf& f = *w.joint;
  const int n = s.n_agents();
  const int64_t t0 = k * s.epoch_ticks, t1 = std::min(t0 + s.epoch_ticks, s.total_ticks);
  const double dt = s.dt_s, r_twr = p.ekf_sigma_twr_m * p.ekf_sigma_twr_m;
  const std::vector<AnchorPacket>& pk = *in.packets;
  std::vector<size_t> ip(static_cast<size_t>(n), 0), id(static_cast<size_t>(n), 0);
  for (AgentSim& a : w.agents) {
    a.pubs.clear();
    a.requests.clear();
    a.last_peer = -1;
  }
  for (int64_t t = t0; t < t1; ++t) {
    // 1. Radio input of this tick, every agent (its own truth decides what it hears).
    for (int i = 0; i < n; ++i)
      agent_radio_input(s, w.agents[static_cast<size_t>(i)], pk, t, ip[static_cast<size_t>(i)], id[static_cast<size_t>(i)]);
    // 2. The joint filter at an EKF tick: every agent's prediction, then TDOA, then TWR (agent order).
    if (t % s.ticks_per_ekf == 0) {
      for (int i = 0; i < n; ++i) {
        AgentSim& a = w.agents[static_cast<size_t>(i)];
        const AccelReading acc = a.accel.take_mean();
        if (in.reference) agent_record_reference(a, t, acc, dt);
        if (t > 0 && acc.samples > 0) f.predict(i, acc.ax_mps2, acc.ay_mps2, acc.samples * dt, a.q);
      }
      if (t % s.ticks_per_tdoa_update == 0) {
        for (int i = 0; i < n; ++i) {
          AgentSim& a = w.agents[static_cast<size_t>(i)];
          TdoaPair pr;
          if (!a.tdoa.take(s, pr)) continue;
          if (in.reference) agent_record_tdoa(a, pr);
          const Point2& ai = p.anchors[static_cast<size_t>(pr.anchor_i)];
          const Point2& aj = p.anchors[static_cast<size_t>(pr.anchor_j)];
          const bool ok = f.update_tdoa(i, ai.x_m, ai.y_m, aj.x_m, aj.y_m, pr.d_m, p.ekf_sigma_tdoa_m, p.gate_sigma) ==
                          UpdateOutcome::kApplied;
          ++(ok ? a.totals.counts.tdoa_applied : a.totals.counts.tdoa_rejected);
          if (in.record_events)
            a.events.push_back({t, MeasurementEvent::kTdoa, i, pr.anchor_i, pr.anchor_j, pr.d_m,
                                p.ekf_sigma_tdoa_m * p.ekf_sigma_tdoa_m, ok});
        }
      }
      for (int i = 0; i < n; ++i) {
        AgentSim& a = w.agents[static_cast<size_t>(i)];
        for (const TwrDelivery& d : a.twr_pending) {
          if (s.peer_check->on) {  // issue 24: the same per-peer test on the joint filter's blocks
            const double nis = peer_nis(d.range_m, p.ekf_sigma_twr_m, f.px(i), f.py(i), f.pxx(i), f.pxy(i), f.pyy(i),
                                        f.px(d.sender), f.py(d.sender), f.pxx(d.sender), f.pxy(d.sender), f.pyy(d.sender));
            if (!peer_check(*s.peer_check, a.check, d.sender, t, p.sim_hz, nis)) {
              ++a.totals.counts.twr_excluded;
              if (in.record_events) a.events.push_back({t, MeasurementEvent::kTwr, i, d.sender, i, d.range_m, r_twr, false});
              continue;
            }
          }
          // d = |p_i - p_j| + n: one scalar update of both blocks (H_i = u^T, H_j = -u^T), R = sigma_twr^2.
          const bool ok = f.update_range(i, d.sender, d.range_m, r_twr, p.gate_sigma) == UpdateOutcome::kApplied;
          if (ok) {
            ++a.totals.counts.twr_applied;
            a.last_peer = d.sender;
          } else {
            ++a.totals.counts.twr_rejected;
          }
          if (in.record_events) a.events.push_back({t, MeasurementEvent::kTwr, i, d.sender, i, d.range_m, r_twr, ok});
        }
        a.twr_pending.clear();
      }
      // 3. Each agent's view of its block, then its metrics sample (SPEC 6) from that view.
      for (int i = 0; i < n; ++i) {
        AgentSim& a = w.agents[static_cast<size_t>(i)];
        a.ekf.set(f.block(i), f.block_cov(i));
        agent_sample(s, in, a, t);
      }
    }
    // 4. Publishing, ranging requests, control on the view, vehicle and accelerometer (agent_step's own).
    const bool control = t % s.ticks_per_control == 0;
    for (int i = 0; i < n; ++i) agent_act(s, in, w.agents[static_cast<size_t>(i)], t, control);
  }
  for (AgentSim& a : w.agents) a.inbox.clear();
}

void run_joint(World& w, const BetweenEpochs& between) {
  for (int64_t k = 0; k < w.epochs(); ++k) {
    central_step(w, k);
    radio_between_epochs(w, k);
    between(k);
  }
}

}  // namespace uwbsim
