#include "agent.h"

#include <algorithm>

#include "../metrics/trace_hash.h"
#include "uwbsim/plugins.h"

namespace uwbsim {

void agent_init(const Scenario& s, int i, AgentSim& a, bool joint) {
  const Params& p = s.prefs;
  const uint64_t id = static_cast<uint64_t>(i);
  a.id = i;
  a.plan = &s.agents[static_cast<size_t>(i)];
  a.vehicle = s.make_vehicle(p);
  a.controller = s.make_controller(p);
  a.accel = Accelerometer(s, id);
  a.tdoa = TdoaReceiver(s, id);
  a.rng_torque = Rng(p.seed, id, Purpose::kTorqueNoise);
  const TrajSample s0 = a.plan->trajectory->sample(a.plan->offset_s);
  a.setpoint = s0;
  a.vehicle->reset(s0.x_m, s0.y_m, s0.vx_mps, s0.vy_mps);
  Rng init(p.seed, id, Purpose::kInitError);
  const double ex = init.normal(p.ekf_init_sigma_pos_m), ey = init.normal(p.ekf_init_sigma_pos_m);
  const double evx = init.normal(p.ekf_init_sigma_vel_mps), evy = init.normal(p.ekf_init_sigma_vel_mps);
  a.start = {s0.x_m + ex, s0.y_m + ey, s0.vx_mps + evx, s0.vy_mps + evy, p.ekf_init_sigma_pos_m, p.ekf_init_sigma_vel_mps,
             p.ekf_accel_bias_sigma_mps2};
  a.view.init(a.start.x_m, a.start.y_m, a.start.vx_mps, a.start.vy_mps, a.start.sigma_pos_m, a.start.sigma_vel_mps,
              a.start.sigma_bias_mps2);
  if (!joint) a.est = s.estimator->make(s, i, a.start);
  a.totals.counts.id = i;
  a.totals.trace = kFnvOffset;
  if (s.flow) {  // its own streams: with flow = off nothing is drawn and every result stays as it was
    a.flow = FlowDeck(s, id);
    a.flow.reset(s0.x_m, s0.y_m);
  }
  if (s.broadcast) broadcast_init(s, i, a.bcast);
  if (s.ranging) a.twr = TwrScheduler(s, i);
}

namespace {
void prefetch_bytes(const void* p, size_t bytes) {
  const char* c = static_cast<const char*>(p);
  for (size_t o = 0; o < bytes; o += 64) __builtin_prefetch(c + o);
}
}  // namespace

void agent_prefetch(const AgentSim& a, bool deep) {
  if (!deep) {  // its pointers, and from its sensors on (the view before them serves scheme central only)
    prefetch_bytes(&a, 128);
    const char* from = reinterpret_cast<const char*>(&a.accel);
    return prefetch_bytes(from, static_cast<size_t>(reinterpret_cast<const char*>(&a + 1) - from));
  }
  if (a.vehicle) prefetch_bytes(a.vehicle.get(), 512);
  if (a.est) prefetch_bytes(a.est.get(), 512);
  prefetch_bytes(a.pubs.data(), a.pubs.capacity() * sizeof(AgentPub));
  if (a.bcast.sr && !a.bcast.inbox.empty()) {  // frames to take: the protocol's table
    prefetch_bytes(a.bcast.sr.get(), sizeof *a.bcast.sr);
    prefetch_bytes(a.bcast.inbox.data(), a.bcast.inbox.size() * sizeof(BcastRx));
  }
}

void agent_epoch_begin(AgentSim& a) {
  a.pubs.clear();
  a.requests.clear();
  a.tape.clear();
  a.last_peer = -1;
  a.packet_cursor = a.inbox_cursor = 0;
}

void agent_sense(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t, bool ekf) {
  const std::vector<AnchorPacket>& pk = *in.packets;
  size_t& ip = a.packet_cursor;
  while (ip < pk.size() && pk[ip].tick == t) {
    const Kinematics& kin = a.vehicle->kin();
    if (a.tdoa.receive(s, pk[ip++], kin.x_m, kin.y_m, t)) ++a.totals.counts.tdoa_lost;
  }
  size_t& id = a.inbox_cursor;
  while (id < a.inbox.size() && a.inbox[id].deliver_tick == t) {
    a.twr_pending.push_back(a.inbox[id++]);
    ++a.totals.counts.ranges_obtained;
  }
  if (s.broadcast) {
    const Kinematics& kin = a.vehicle->kin();
    broadcast_input(s, a.bcast, a.id, t, kin.x_m, kin.y_m, a.estimate(), a.twr_pending, a.totals.counts);
  }
  if (!ekf) return;
  EstimatorInput& e = a.input;
  e.tick = t;
  e.agent = a.id;
  const AccelReading acc = a.accel.take_mean();
  const bool predict = t > 0 && acc.samples > 0;
  e.ax_mps2 = predict ? acc.ax_mps2 : 0;
  e.ay_mps2 = predict ? acc.ay_mps2 : 0;
  e.dt_s = predict ? acc.samples * s.dt_s : 0;
  e.tdoa = t % s.ticks_per_tdoa_update == 0 && a.tdoa.take(s, e.tdoa_pair);  // the freshest pair at its slot (SPEC 3.5)
  e.flow = s.flow && a.flow_waiting;
  if (e.flow) {
    a.flow_waiting = false;
    e.flow_frame = a.flow_frame;
    e.tof_valid = a.tof_valid;
    e.tof_height_m = a.tof_height_m;
  }
  e.twr.swap(a.twr_pending);
  a.twr_pending.clear();
  e.truth = a.vehicle->kin();
}

EstimatorBooks agent_books(const EpochInput& in, AgentSim& a) {
  return {a.totals.counts, a.check, in.record_events ? &a.events : nullptr, a.last_peer};
}

void agent_sample(const Scenario& s, const EpochInput& in, AgentSim& a) {
  const int64_t t = a.input.tick;
  const Kinematics& kin = a.vehicle->kin();
  const Ekf& ekf = a.estimate();
  const double pxx = ekf.pxx(), pxy = ekf.pxy(), pyy = ekf.pyy();
  check_sample(s, a.id, t, kin.x_m, kin.y_m, ekf.px(), ekf.py(), pxx, pxy, pyy);  // stops a diverging run
  a.totals.errors.add(kin.x_m - ekf.px(), kin.y_m - ekf.py(), pxx, pxy, pyy);
  const double tr[4] = {kin.x_m, kin.y_m, ekf.px(), ekf.py()};
  hash_doubles(a.totals.trace, tr, 4);
  const int zone = in_zone(s, kin.x_m, kin.y_m) ? 1 : 0;
  if (in.logging && t % s.ticks_per_log == 0)
    a.log_rows.push_back({t, a.id, kin.x_m, kin.y_m, ekf.px(), ekf.py(), a.setpoint.x_m, a.setpoint.y_m, pxx, pxy, pyy,
                          ekf.vx(), ekf.vy(), ekf.bx(), ekf.by(), zone});
  if (in.tape)
    a.tape.push_back({a.input, ekf.px(), ekf.py(), ekf.vx(), ekf.vy(), ekf.bx(), ekf.by(), pxx, pxy, pyy, a.setpoint.x_m,
                      a.setpoint.y_m, zone});
}

namespace {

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

// peer_auth = on: the radio seals the pairwise request's two frames as deck B's engine does (uwb_auth.h):
// REQ_A (in the Poll) answers nothing; REQ_B is bound to REQ_A, in place of the Answer-PW the simulator
// does not model. The counters are this agent's request counters (one per frame).
bool seal_request(const Scenario& s, AgentSim& a, TwrRequest& req) {
  if (!s.auth->on) return true;
  req.ctr_b = ++a.request_ctr;
  return peer_link_seal_bytes(*s.auth, req.pw_frame_a.data(), req.pw_len_a, req.pw_frame_a.size(), req.ctr, 0) &&
         peer_link_seal_bytes(*s.auth, req.pw_frame_b.data(), req.pw_len_b, req.pw_frame_b.size(), req.ctr_b, req.ctr);
}

}  // namespace

void agent_act(const Scenario& s, const EpochInput& in, AgentSim& a, int64_t t, bool control) {
  const Ekf& est = a.estimate();
  if (s.ranging) {
    const Kinematics& kin = a.vehicle->kin();
    a.pubs.push_back({kin.x_m, kin.y_m, est.px(), est.py(), est.pxx(), est.pxy(), est.pyy()});
    if (a.bcast.air_pos) a.bcast.air_pos[(a.pubs.size() - 1) * a.bcast.air_stride] = {kin.x_m, kin.y_m};
    if (s.broadcast) broadcast_act(s, a.bcast, t, kin.x_m, kin.y_m, est);
    int to = 0;
    bool due = !s.broadcast && a.twr.due(t, a.neighbours, in.ranging_all_peers, to);
    // peer_check: an excluded peer's turn goes to the next peer, but for its probes (peer_check.h).
    for (int tries = 0; due && s.peer_check->on && !peer_turn(*s.peer_check, a.check, to) && tries < s.n_agents(); ++tries)
      due = a.twr.pass_on(a.neighbours, in.ranging_all_peers, to);
    if (due) {
      a.requests.push_back({t, a.id, to, kin.x_m, kin.y_m});
      TwrRequest& req = a.requests.back();
      req.ctr = ++a.request_ctr;
      if (a.est && !a.est->begin_request(req)) {
        a.requests.pop_back();  // the scheme sends nothing (pairwise: the previous exchange is still in flight)
        ++a.totals.counts.twr_skipped;
      } else if (req.pairwise && !seal_request(s, a, req)) {
        a.requests.pop_back();  // never for the v2 frames' arrays
        a.est->no_reply(NoReply::kNotApplied);
        ++a.totals.counts.twr_skipped;
      }
    }
  }
  if (control) {
    a.setpoint = a.plan->trajectory->sample(t * s.dt_s + a.plan->offset_s);
    a.controller->command(a.setpoint, est, s.ticks_per_control * s.dt_s, a.ax_cmd, a.ay_cmd);
  }
  a.vehicle->step(a.ax_cmd, a.ay_cmd, a.rng_torque);
  const Kinematics& kin = a.vehicle->kin();
  a.accel.sample(kin.ax_mps2, kin.ay_mps2);
  if (s.flow) step_flow(s, a, t);
}

}  // namespace uwbsim
