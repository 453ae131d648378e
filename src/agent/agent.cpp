#include "agent.h"

#include <algorithm>
#include <cmath>

#include "../adversary/peer_check.h"
#include "../metrics/trace_hash.h"
#include "../radio/channel/channel.h"
#include "uwbsim/measurement.h"

namespace uwbsim {

namespace {

// robust=nlos_map: the channel's prior on a measurement's NLOS excess, for the links the estimate
// predicts blocked by the surveyed obstacles (src/estimator/robust.h); none in any other mode.
NlosPrior map_prior(const channel::Channel::ErrorPrior& e) { return {e.mean_m, e.variance_m2, e.nlos}; }
bool map_aware(const Scenario& s) { return s.robust->mode == RobustMode::kNlosMap && s.channel; }

}  // namespace

bool filter_tdoa(const Scenario& s, Ekf& ekf, int anchor_i, int anchor_j, double d_m, RobustState& st, RobustCounts& c) {
  const Params& p = s.prefs;
  const Point2& ai = p.anchors[static_cast<size_t>(anchor_i)];
  const Point2& aj = p.anchors[static_cast<size_t>(anchor_j)];
  if (s.robust->mode == RobustMode::kOff)
    return mm_tdoa_update(ekf, ai.x_m, ai.y_m, aj.x_m, aj.y_m, d_m, p.ekf_sigma_tdoa_m, p.gate_sigma, 0.0, 0.0,
                          p.ekf_tdoa_iterations) ==
           UpdateOutcome::kApplied;
  const auto m = mm_tdoa(ekf.x(), ai.x_m, ai.y_m, aj.x_m, aj.y_m, d_m, p.ekf_sigma_tdoa_m);
  const NlosPrior map = map_aware(s) ? map_prior(s.channel->tdoa_error_prior({ekf.px(), ekf.py()}, ai, aj)) : NlosPrior{};
  return m && robust_update(ekf, *m, 0.0, *s.robust, st, c, robust_nlos_prior(*s.robust, map)) == UpdateOutcome::kApplied;
}

TwrOutcome filter_twr(const Scenario& s, Ekf& ekf, const TwrDelivery& d, RobustState& st, RobustCounts& c, double& z,
                      double& r) {
  // NLOS-aware modes: the range's expected excess is removed and its variance joins sigma_twr before the
  // scheme, so CU and CI-CU weigh the range with it (robust.h).
  const NlosPrior prior = robust_nlos_prior(
      *s.robust, map_aware(s) ? map_prior(s.channel->twr_error_prior({ekf.px(), ekf.py()}, {d.peer_x_m, d.peer_y_m}))
                              : NlosPrior{});
  const double sigma_twr_m = prior.variance_m2 > 0 ? std::sqrt(s.prefs.ekf_sigma_twr_m * s.prefs.ekf_sigma_twr_m + prior.variance_m2)
                                                  : s.prefs.ekf_sigma_twr_m;
  const RangeInput ri{d.range_m - prior.mean_m, sigma_twr_m, ekf.px(), ekf.py(), ekf.pxx(), ekf.pxy(), ekf.pyy(),
                      d.peer_x_m, d.peer_y_m, d.peer_pxx, d.peer_pxy, d.peer_pyy};
  if (!s.scheme->range_update(ri, z, r)) return TwrOutcome::kSkipped;
  bool ok;
  if (s.robust->mode == RobustMode::kOff) {
    ok = mm_twr_update(ekf, d.peer_x_m, d.peer_y_m, z, r, s.prefs.gate_sigma) == UpdateOutcome::kApplied;
  } else {
    const auto m = mm_twr(ekf.x(), d.peer_x_m, d.peer_y_m, z, r);
    NlosPrior counted;  // the prior is already in z and r; only its flag is passed on, for the count
    counted.nlos = prior.nlos;
    ok = m && robust_update(ekf, *m, 0.0, *s.robust, st, c, counted) == UpdateOutcome::kApplied;
  }
  return ok ? TwrOutcome::kApplied : TwrOutcome::kRejected;
}

void agent_init(const Scenario& s, int i, AgentSim& a) {
  const Params& p = s.prefs;
  const uint64_t id = static_cast<uint64_t>(i);
  a.id = i;
  a.plan = &s.agents[static_cast<size_t>(i)];
  a.vehicle = s.make_vehicle(p);
  a.controller = s.make_controller(p);
  a.q = EkfNoise::from(p);
  a.accel = Accelerometer(s, id);
  a.tdoa = TdoaReceiver(s, id);
  a.rng_torque = Rng(p.seed, id, Purpose::kTorqueNoise);
  const TrajSample s0 = a.plan->trajectory->sample(a.plan->offset_s);
  a.setpoint = s0;
  a.vehicle->reset(s0.x_m, s0.y_m, s0.vx_mps, s0.vy_mps);
  Rng init(p.seed, id, Purpose::kInitError);
  const double ex = init.normal(p.ekf_init_sigma_pos_m), ey = init.normal(p.ekf_init_sigma_pos_m);
  const double evx = init.normal(p.ekf_init_sigma_vel_mps), evy = init.normal(p.ekf_init_sigma_vel_mps);
  a.ekf.init(s0.x_m + ex, s0.y_m + ey, s0.vx_mps + evx, s0.vy_mps + evy, p.ekf_init_sigma_pos_m, p.ekf_init_sigma_vel_mps,
             p.ekf_accel_bias_sigma_mps2);
  a.totals.counts.id = i;
  a.totals.trace = kFnvOffset;
  if (s.flow) {  // its own streams: with flow = off nothing is drawn and every result stays as it was
    a.flow = FlowDeck(s, id);
    a.flow.reset(s0.x_m, s0.y_m);
  }
  if (s.broadcast) broadcast_init(s, i, a.bcast);
  if (s.ranging) a.twr = TwrScheduler(s, i);
  if (s.ranging && s.scheme->cross_covariance) pairwise_init(s, i, a.pw);
}

namespace {

// A TWR range through the scheme (SPEC 5) into the filter (SPEC 4).
void apply_twr(const Scenario& s, const EpochInput& in, AgentSim& a, const TwrDelivery& d, int64_t t) {
  Ekf& ekf = a.ekf;
  if (a.pw.on) {  // pairwise: our half of the joint update the responder already applied
    const bool ok = pairwise_finish(s, a.pw, ekf, d, a.totals.counts, a.check, t);
    if (ok) a.last_peer = d.sender;
    if (in.record_events) a.events.push_back({t, MeasurementEvent::kTwr, a.id, d.sender, a.id, d.range_m, 0.0, ok});
    return;
  }
  double z = 0, r = 0;
  AgentResult& c = a.totals.counts;
  if (s.peer_check->on) {  // issue 24: tested before the scheme weighs it; an excluded peer's range is not fused
    const double nis = peer_nis(d.range_m, s.prefs.ekf_sigma_twr_m, ekf.px(), ekf.py(), ekf.pxx(), ekf.pxy(), ekf.pyy(),
                                d.peer_x_m, d.peer_y_m, d.peer_pxx, d.peer_pxy, d.peer_pyy);
    if (!peer_check(*s.peer_check, a.check, d.sender, t, s.prefs.sim_hz, nis)) {
      ++c.twr_excluded;
      if (in.record_events) a.events.push_back({t, MeasurementEvent::kTwr, a.id, d.sender, a.id, d.range_m, 0.0, false});
      return;
    }
  }
  const TwrOutcome o = filter_twr(s, ekf, d, a.robust_twr, a.robust_counts, z, r);
  if (o == TwrOutcome::kSkipped) {
    ++c.twr_skipped;
    if (in.record_events) a.events.push_back({t, MeasurementEvent::kTwr, a.id, d.sender, a.id, d.range_m, 0.0, false});
    return;
  }
  const bool ok = o == TwrOutcome::kApplied;
  if (ok) {
    ++c.twr_applied;
    a.last_peer = d.sender;
  } else {
    ++c.twr_rejected;
  }
  if (in.record_events) a.events.push_back({t, MeasurementEvent::kTwr, a.id, d.sender, a.id, z, r, ok});
}

// The freshest TDOA pair into the filter at its update slot (SPEC 3.5, 4).
void apply_tdoa(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t) {
  TdoaPair pr;
  if (!a.tdoa.take(s, pr)) return;
  if (in.reference) agent_record_tdoa(a, pr);  // the oracle gets the very pair the agent's filter gets
  if (in.flight_log) flight_tdoa(a, pr);
  const Params& p = s.prefs;
  const Point2& ai = p.anchors[static_cast<size_t>(pr.anchor_i)];
  const Point2& aj = p.anchors[static_cast<size_t>(pr.anchor_j)];
  const PairwisePrior pw_prior =
      a.pw.on ? pairwise_prior(a.pw, a.ekf, mm_tdoa(a.ekf.x(), ai.x_m, ai.y_m, aj.x_m, aj.y_m, pr.d_m, p.ekf_sigma_tdoa_m))
              : PairwisePrior{};
  const bool ok = filter_tdoa(s, a.ekf, pr.anchor_i, pr.anchor_j, pr.d_m, a.robust_tdoa, a.robust_counts);
  if (ok) pairwise_applied(a.pw, pw_prior);  // sigma <- (I - K H) sigma
  AgentResult& c = a.totals.counts;
  ++(ok ? c.tdoa_applied : c.tdoa_rejected);
  if (in.record_events)
    a.events.push_back({t, MeasurementEvent::kTdoa, a.id, pr.anchor_i, pr.anchor_j, pr.d_m,
                        p.ekf_sigma_tdoa_m * p.ekf_sigma_tdoa_m, ok});
}

// The latest Flowdeck frame into the filter (issue 15, mm_flow.cpp): one scalar update per axis at the
// latest ToF height. A frame is dropped (and counted) while there is no valid height.
void apply_flow(const Scenario& s, AgentSim& a) {
  if (!a.flow_waiting) return;
  a.flow_waiting = false;
  AgentResult& c = a.totals.counts;
  if (!a.tof_valid) {
    ++c.flow_dropped;
    return;
  }
  const Params& p = s.prefs;
  const FlowReading& f = a.flow_frame;
  const double z = a.tof_height_m, sz = tof_sigma_m(z), sc = p.ekf_flow_sigma_counts;
  const bool ok_x = mm_flow_update(a.ekf, 0, f.count_x, f.frame_s, z, sc, sz, p.gate_sigma) == UpdateOutcome::kApplied;
  const bool ok_y = mm_flow_update(a.ekf, 1, f.count_y, f.frame_s, z, sc, sz, p.gate_sigma) == UpdateOutcome::kApplied;
  ++(ok_x && ok_y ? c.flow_applied : c.flow_rejected);
}

// The Flowdeck after the dynamics of tick t: a frame ends / a height is read when due.
void step_flow(const Scenario& s, AgentSim& a, int64_t t) {
  const Kinematics& kin = a.vehicle->kin();
  const FlowDeck::Output o = a.flow.step(t, kin.x_m, kin.y_m, s.prefs.flow_height_m, kin.roll_rad, kin.pitch_rad);
  if (o.tof) {
    a.tof_valid = a.flow.tof().valid;
    if (a.tof_valid) a.tof_height_m = a.flow.tof().height_m;
  }
  if (!o.flow) return;
  AgentResult& c = a.totals.counts;
  if (!a.flow.flow().valid()) {
    ++c.flow_dropped;  // the sensor's limits (FlowDrop)
    return;
  }
  if (a.flow_waiting) ++c.flow_dropped;  // superseded before an EKF tick (only when flow_hz > ekf_hz)
  a.flow_frame = a.flow.flow();
  a.flow_waiting = true;
}

// Metrics (SPEC 6) and the trace hash at an EKF sample; a log row when due.
void sample(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t) {
  const Kinematics& kin = a.vehicle->kin();
  const Ekf& ekf = a.ekf;
  const double pxx = ekf.pxx(), pxy = ekf.pxy(), pyy = ekf.pyy();
  check_sample(s, a.id, t, kin.x_m, kin.y_m, ekf.px(), ekf.py(), pxx, pxy, pyy);  // stops a diverging run
  a.totals.errors.add(kin.x_m - ekf.px(), kin.y_m - ekf.py(), pxx, pxy, pyy);
  const double tr[4] = {kin.x_m, kin.y_m, ekf.px(), ekf.py()};
  hash_doubles(a.totals.trace, tr, 4);
  if (in.logging && t % s.ticks_per_log == 0)
    a.log_rows.push_back({t, a.id, kin.x_m, kin.y_m, ekf.px(), ekf.py(), a.setpoint.x_m, a.setpoint.y_m, pxx, pxy, pyy,
                          ekf.vx(), ekf.vy(), ekf.bx(), ekf.by(), in_zone(s, kin.x_m, kin.y_m) ? 1 : 0});
}

}  // namespace

void agent_step(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t k) {
  const int64_t t0 = k * s.epoch_ticks, t1 = std::min(t0 + s.epoch_ticks, s.total_ticks);
  const double dt = s.dt_s;
  const std::vector<AnchorPacket>& pk = *in.packets;
  a.pubs.clear();
  a.requests.clear();
  a.last_peer = -1;
  size_t ip = 0, id = 0;
  // The next EKF and control ticks (multiples of their periods), kept instead of a division per tick.
  const int64_t tpe = s.ticks_per_ekf, tpc = s.ticks_per_control;
  int64_t next_ekf = (t0 + tpe - 1) / tpe * tpe, next_control = (t0 + tpc - 1) / tpc * tpc;
  for (int64_t t = t0; t < t1; ++t) {
    agent_radio_input(s, a, pk, t, ip, id);  // in (tick, sender) order

    if (t == next_ekf) {
      next_ekf += tpe;
      const AccelReading acc = a.accel.take_mean();
      if (in.reference) agent_record_reference(a, t, acc, dt);
      if (in.flight_log) flight_begin(a, t, acc, dt);
      if (t > 0 && acc.samples > 0) a.ekf.predict(acc.ax_mps2, acc.ay_mps2, acc.samples * dt, a.q);
      if (t > 0 && acc.samples > 0 && a.pw.on) pairwise_predict(a.pw, acc.samples * dt);  // sigma <- F sigma
      if (t % s.ticks_per_tdoa_update == 0) apply_tdoa(s, in, a, t);
      if (s.flow) apply_flow(s, a);
      for (const TwrDelivery& d : a.twr_pending) apply_twr(s, in, a, d, t);
      a.twr_pending.clear();
      sample(s, in, a, t);
      if (in.flight_log) flight_end(s, a);
    }

    const bool control = t == next_control;
    if (control) next_control += tpc;
    agent_act(s, in, a, t, control);
  }
  a.inbox.clear();
  a.totals.counts.robust_rejected = static_cast<int64_t>(a.robust_counts.rejected);
  a.totals.counts.robust_downweighted = static_cast<int64_t>(a.robust_counts.downweighted);
  a.totals.counts.robust_recovered = static_cast<int64_t>(a.robust_counts.recovered);
}

void agent_radio_input(const Scenario& s, AgentSim& a, const std::vector<AnchorPacket>& pk, int64_t t, size_t& ip,
                       size_t& id) {
  while (ip < pk.size() && pk[ip].tick == t) {
    const Kinematics& kin = a.vehicle->kin();
    if (a.tdoa.receive(s, pk[ip++], kin.x_m, kin.y_m, t)) ++a.totals.counts.tdoa_lost;
  }
  while (id < a.inbox.size() && a.inbox[id].deliver_tick == t) {
    a.twr_pending.push_back(a.inbox[id++]);
    ++a.totals.counts.ranges_obtained;
  }
  if (s.broadcast) {
    const Kinematics& kin = a.vehicle->kin();
    broadcast_input(s, a.bcast, a.id, t, kin.x_m, kin.y_m, a.twr_pending, a.totals.counts);
  }
}

void agent_act(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t, bool control) {
  if (s.ranging) {
    const Kinematics& kin = a.vehicle->kin();
    a.pubs.push_back({kin.x_m, kin.y_m, a.ekf.px(), a.ekf.py(), a.ekf.pxx(), a.ekf.pxy(), a.ekf.pyy()});
    if (s.broadcast) broadcast_act(s, a.bcast, t, kin.x_m, kin.y_m, a.ekf);
    int to = 0;
    bool due = !s.broadcast && a.twr.due(t, a.neighbours, in.ranging_all_peers, to);
    // peer_check: an excluded peer's turn goes to the next peer, but for its probes (peer_check.h).
    for (int tries = 0; due && s.peer_check->on && !peer_turn(*s.peer_check, a.check, to) && tries < s.n_agents(); ++tries)
      due = a.twr.pass_on(a.neighbours, in.ranging_all_peers, to);
    if (due) {
      a.requests.push_back({t, a.id, to, kin.x_m, kin.y_m});
      a.requests.back().ctr = ++a.request_ctr;
      if (a.pw.on && !pairwise_begin(s, a.pw, a.ekf, a.id, a.requests.back())) {
        a.requests.pop_back();  // the previous exchange is still in flight
        ++a.totals.counts.twr_skipped;
      }
    }
  }
  if (control) {
    a.setpoint = a.plan->trajectory->sample(t * s.dt_s + a.plan->offset_s);
    a.controller->command(a.setpoint, a.ekf, s.ticks_per_control * s.dt_s, a.ax_cmd, a.ay_cmd);
  }
  a.vehicle->step(a.ax_cmd, a.ay_cmd, a.rng_torque);
  const Kinematics& kin = a.vehicle->kin();
  a.accel.sample(kin.ax_mps2, kin.ay_mps2);
  if (s.flow) step_flow(s, a, t);
}

void agent_sample(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t) { sample(s, in, a, t); }

void agent_record_tdoa(AgentSim& a, const TdoaPair& pr) {
  ReferenceTick& rt = a.ref.ticks.back();
  rt.tdoa = true;
  rt.anchor_i = pr.anchor_i;
  rt.anchor_j = pr.anchor_j;
  rt.tdoa_d_m = pr.d_m;
}

void agent_record_reference(AgentSim& a, int64_t t, const AccelReading& acc, double dt_s) {
  const Kinematics& kin = a.vehicle->kin();
  ReferenceTick rt;
  rt.tick = t;
  rt.true_x_m = kin.x_m;
  rt.true_y_m = kin.y_m;
  if (t > 0 && acc.samples > 0) {
    rt.ax_mps2 = acc.ax_mps2;
    rt.ay_mps2 = acc.ay_mps2;
    rt.dt_s = acc.samples * dt_s;
  }
  rt.twr_begin = rt.twr_end = static_cast<uint32_t>(a.ref.twr.size());
  for (const TwrDelivery& d : a.twr_pending) a.ref.twr.push_back({d.sender, d.range_m});
  rt.twr_end = static_cast<uint32_t>(a.ref.twr.size());
  a.ref.ticks.push_back(rt);
}

}  // namespace uwbsim
