#include "crazyflie_estimator.h"

#include <algorithm>
#include <cmath>

#include "lift.h"
#include "uwb_range_step.h"
#include "uwbsim/error.h"
#include "../../estimator/robust.h"
#include "../../adversary/adversary.h"
#include "../../adversary/peer_check.h"

namespace uwbsim::crazyflie {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

uint32_t tick_ms(const Scenario& s, int64_t t) { return static_cast<uint32_t>(t * 1000 / s.prefs.sim_hz); }

// flowdeck::kCountsPerPixel * kPixels / kThetaPix: counts per radian of flow (sensors/flow.h, upstream mm_flow.c).
double counts_per_rad() { return flowdeck::kCountsPerPixel * flowdeck::kPixels / flowdeck::kThetaPix; }

}  // namespace

void validate(const Scenario& s) {
  // The estimator seam's contract: a combination an implementation does not run is refused naming `estimator`.
  const std::string where = s.prefs.where_of("estimator", "estimator");
  const std::string sch = s.scheme_name();
  uwb_scheme_t scheme;
  const bool pairwise = s.ranging && s.scheme->cross_covariance;
  // scheme=ci: deck B's scheme 5 (uwb_range_step_ci into the patched MeasurementTypeDistanceScaled).
  const bool ci = s.ranging && s.scheme->covariance_intersection;
  if (s.ranging && !pairwise && !ci && uwb_scheme_from_name(sch.c_str(), &scheme) != 0)
    throw InputError(where, "estimator", "'crazyflie' does not run scheme=" + sch +
                     " (the drone has no central filter: its filter is its own)",
                     "scheme=simple, cu, cicu, ci or pairwise with estimator=crazyflie, or estimator=uwbsim");
  if (pairwise && s.n_agents() > static_cast<int>(UWB_PW_MAX_AGENTS))
    throw InputError(where, "estimator", "'crazyflie' with scheme=pairwise and " + std::to_string(s.n_agents()) +
                     " agents", "at most " + std::to_string(UWB_PW_MAX_AGENTS) +
                     " agents: deck B keeps the pairwise factors for UWB_PW_MAX_AGENTS (firmware/include/uwb_pw_link.h)");
  if (pairwise && s.adversary && s.adversary->mode == AdversaryMode::kLiar)
    throw InputError(where, "estimator", "'crazyflie' with scheme=pairwise does not put a liar's claim in its frames",
                     "adversary other than liar with estimator=crazyflie and scheme=pairwise");
  if (s.robust && s.robust->mode != RobustMode::kOff)
    throw InputError(where, "estimator", "'crazyflie' has upstream's own TDoA outlier filter, not robust=" + s.prefs.robust,
                     "robust=off with estimator=crazyflie");
  if (s.peer_check && s.peer_check->on)
    throw InputError(where, "estimator", "'crazyflie' does not run peer_check=on (not wired to the drone's filter)",
                     "peer_check=off with estimator=crazyflie");
}

void CrazyflieEstimator::init(const Scenario& s, int id, double x_m, double y_m, double vx_mps, double vy_mps) {
  const Params& p = s.prefs;
  id_ = id;
  last_ms_ = 0;
  roll_prev_ = pitch_prev_ = 0;
  wx_ = wy_ = 0;
  tof_rng_ = Rng(p.seed, static_cast<uint64_t>(id), Purpose::kTofNoise);
  f_.init(static_cast<float>(x_m), static_cast<float>(y_m), static_cast<float>(p.flow_height_m),
          static_cast<float>(vx_mps), static_cast<float>(vy_mps), static_cast<float>(p.ekf_init_sigma_pos_m),
          static_cast<float>(p.ekf_init_sigma_vel_mps), 0);
  st_ = f_.state();
  st_ms_ = 0;
  queue_.clear();
  pw_.reset();
  if (s.ranging && s.scheme->cross_covariance) {  // deck B's link, configured as uwb_peer_twr_configure does
    pw_ = std::make_unique<uwb_pw_link_t>();
    *pw_ = uwb_pw_link_t{};
    uwb_pw_link_init(pw_.get(), static_cast<uint8_t>(id), static_cast<uint8_t>(s.n_agents()));
    pw_->clock_us = 0;
    ops_.get_estimate = &CrazyflieEstimator::get_estimate;
    ops_.enqueue_distance = nullptr;
    ops_.enqueue_pairwise = &CrazyflieEstimator::enqueue_pairwise;
    // The patched image's deck B: the whole filter read, each half a state scalar (issue 21 item 3).
    ops_.get_kalman = &CrazyflieEstimator::get_kalman;
    ops_.enqueue_state_scalar = &CrazyflieEstimator::enqueue_state_scalar;
    sigma_twr_m_ = p.ekf_sigma_twr_m;
  }
}

// Deck B's getEstimate: the position and its xy covariance of the latest filter iteration
// (estimatorKalmanGetPositionCovXY) and the height.
bool CrazyflieEstimator::get_estimate(void* ctx, uwb_pos_estimate_t* est, float* z_m) {
  const CfState& s = static_cast<const CrazyflieEstimator*>(ctx)->st_;
  if (!std::isfinite(s.S[0]) || !std::isfinite(s.S[1]) || !std::isfinite(s.S[2])) return false;
  est->x_m = s.S[0];
  est->y_m = s.S[1];
  est->pxx_m2 = s.P[0];
  est->pxy_m2 = s.P[1];
  est->pyy_m2 = s.P[10];
  *z_m = s.S[2];
  return true;
}

// Deck B's enqueuePairwise: MeasurementTypeDistanceRelative into upstream's queue (false when full).
bool CrazyflieEstimator::enqueue_pairwise(void* ctx, const distanceMeasurement_t* rel, const distanceMeasurement_t* abs) {
  (void)abs;
  auto* e = static_cast<CrazyflieEstimator*>(ctx);
  if (e->queue_full()) return false;
  Queued q{};
  q.scalar = false;
  q.dist = *rel;
  e->queue_.push_back(q);
  return true;
}

// Deck B's getKalman: the patched estimatorKalmanGetSnapshot (S, R, P of the latest filter iteration).
bool CrazyflieEstimator::get_kalman(void* ctx, uwb_pw_kalman_t* k) {
  const CfState& s = static_cast<const CrazyflieEstimator*>(ctx)->st_;
  std::copy(s.S.begin(), s.S.end(), k->S);
  std::copy(s.R.begin(), s.R.end(), k->R);
  std::copy(s.P.begin(), s.P.end(), k->P);
  return true;
}

// Deck B's enqueueStateScalar: MeasurementTypeStateScalar into upstream's queue (false when full).
bool CrazyflieEstimator::enqueue_state_scalar(void* ctx, const float h[UWB_PW_KF_N], float error, float std_dev) {
  auto* e = static_cast<CrazyflieEstimator*>(ctx);
  if (e->queue_full()) return false;
  Queued q{};
  q.scalar = true;
  std::copy(h, h + UWB_PW_KF_N, q.h);
  q.error = error;
  q.std_dev = std_dev;
  e->queue_.push_back(q);
  return true;
}

// updateQueuedMeasurements for the halves, in queue order (cf_core.c: the patched cases).
void CrazyflieEstimator::apply_queue() {
  for (const Queued& q : queue_) {
    if (q.scalar) {
      f_.state_scalar(q.h, q.error, q.std_dev);
    } else {
      f_.distance_relative(q.dist);
    }
  }
  queue_.clear();
}

namespace {
uint64_t ms_to_us(uint32_t ms) { return static_cast<uint64_t>(ms) * 1000u; }
}  // namespace

// The requester's Poll (REQ_A) and Final (REQ_B) payloads, as deck B's engine makes them (pw_request).
bool CrazyflieEstimator::begin_request(TwrRequest& req) {
  if (!pw_) return true;
  uwb_pw_link_t* l = pw_.get();
  // The previous exchange is still in flight (its Report comes at a later tick): the slot is skipped,
  // as deck B's engine does not poll while it waits for a Report.
  if (l->pending != 0u) return false;
  if (!uwb_pw_link_request(l, &ops_, this, ms_to_us(st_ms_), static_cast<uint8_t>(req.to), ++seq_)) return false;
  // The DS-TWR timestamps of the Final are the radio's business (the simulator's range comes from
  // the true positions, SPEC 3.5): zeros.
  if (uwb_pw_req_a_encode(&l->scratch_req_a, req.pw_frame_a.data(), req.pw_frame_a.size()) < 0 ||
      uwb_pw_req_b_encode(&l->final_msg, req.pw_frame_b.data(), req.pw_frame_b.size()) < 0) {
    uwb_pw_link_end_request(l, ms_to_us(st_ms_));  // nothing went out (pending 1: abort, not applied)
    l->cnt.plain++;
    return false;
  }
  req.pairwise = true;
  return true;
}

// The responder: Poll (its gen settles ours, or silence), then the Final: the joint update, our half
// into the queue, the Report back (on_poll and on_req_b of deck B's engine).
TwrRefusal CrazyflieEstimator::respond(const Scenario& s, const TwrRequest& r, TwrRefusal why, TwrDelivery& d,
                                       AgentResult& c, NoReply& requester_aborts) {
  requester_aborts = NoReply::kNotApplied;  // the responder never measured: it cannot have applied anything
  if (!pw_ || !r.pairwise || why != TwrRefusal::kNone) return why;
  uwb_pw_link_t* l = pw_.get();
  const uint64_t now_us = ms_to_us(st_ms_);
  uwb_pw_req_a_msg_t a;
  if (uwb_pw_req_a_decode(r.pw_frame_a.data(), r.pw_len_a, &a) != 0) return TwrRefusal::kLink;
  if (!uwb_pw_link_poll(l, now_us, static_cast<uint8_t>(r.from), &a)) {
    ++c.twr_skipped;
    return TwrRefusal::kLink;  // silent: no Answer, so no Final went out
  }
  l->have_req_a = 0;
  uwb_pw_req_b_msg_t b;
  if (uwb_pw_req_b_decode(r.pw_frame_b.data(), r.pw_len_b, &b) != 0 ||
      uwb_pw_request_from_wire(&l->req_a, &b, &l->rq) != 0) {
    requester_aborts = NoReply::kMaybeApplied;  // the Final went out
    return TwrRefusal::kLink;
  }
  uwb_pw_handoff_t ho{};
  const uwb_pw_status_t st = uwb_pw_link_respond(l, &ops_, this, now_us, static_cast<float>(d.range_m),
                                                 static_cast<float>(sigma_twr_m_), static_cast<uint8_t>(r.from), &ho);
  if (st == UWB_PW_OK && ho.queued) {
    ++c.twr_applied;
  } else {
    ++c.twr_skipped;  // refused, degenerate, or the queue refused the half (NAK: the requester applies nothing)
  }
  uwb_pw_report_to_wire(&l->rep, &l->rep_msg);
  if (uwb_pw_report_encode(&l->rep_msg, d.pw_report.data(), d.pw_report.size()) < 0) {
    requester_aborts = NoReply::kMaybeApplied;
    return TwrRefusal::kLink;
  }
  (void)s;
  d.pairwise = true;
  return TwrRefusal::kNone;
}

void CrazyflieEstimator::no_reply(NoReply how) {
  if (!pw_) return;
  if (how == NoReply::kMaybeApplied && pw_->pending == 1u) pw_->pending = 2;  // the Final went out
  uwb_pw_link_end_request(pw_.get(), ms_to_us(st_ms_));
}

// The requester at the Report (on_answer's gen, then on_report): our half into the queue.
int CrazyflieEstimator::finish(const Scenario& s, const TwrDelivery& d, int64_t tick, AgentResult& c,
                               std::vector<MeasurementEvent>* events) {
  (void)s;
  uwb_pw_link_t* l = pw_.get();
  const uint64_t now_us = ms_to_us(st_ms_);
  auto event = [&](double z, double r, bool ok) {
    if (events) events->push_back({tick, MeasurementEvent::kTwr, id_, d.sender, id_, z, r, ok});
  };
  uwb_pw_report_msg_t m;
  if (!d.pairwise || l->pending == 0u || uwb_pw_report_decode(d.pw_report.data(), d.pw_report_len, &m) != 0 ||
      m.h.sender_id != static_cast<uint8_t>(d.sender)) {
    if (l->pending != 0u) l->pending = 2;
    uwb_pw_link_end_request(l, now_us);  // as a Report that never came
    ++c.twr_skipped;
    event(d.range_m, 0.0, false);
    return -1;
  }
  uwb_pw_link_answer(l, now_us, m.h.sender_id, m.h.gen, 0u);  // the Answer-PW: the responder's gen before, never unresolved
  l->pending = 2;  // the Final went out (handle_sent)
  uwb_pw_report_from_wire(&m, &l->rep);
  uwb_pw_handoff_t ho{};
  const uwb_pw_status_t st = uwb_pw_link_report(l, &ops_, this, now_us, static_cast<float>(sigma_twr_m_), &ho);
  if (st != UWB_PW_OK || !ho.queued) {
    ++c.twr_skipped;
    event(d.range_m, 0.0, false);
    return -1;
  }
  ++c.twr_applied;
  event(ho.meas.z_m, ho.meas.r_m2, true);
  return d.sender;
}

int CrazyflieEstimator::step(const Scenario& s, const CfTick& in, AgentResult& c, std::vector<MeasurementEvent>* events) {
  int last_peer = -1;
  const Params& p = s.prefs;
  const uint32_t now_ms = tick_ms(s, in.tick);
  const double h = p.flow_height_m;
  // The IMU over the tick: tilt at mid-tick, rates as the tilt's change over the tick.
  ImuSample imu{};
  const bool have_imu = in.acc.samples > 0;
  if (have_imu) {
    const double dt = in.acc.samples * s.dt_s;
    const double roll_rate = (in.roll_rad - roll_prev_) / dt, pitch_rate = (in.pitch_rad - pitch_prev_) / dt;
    const BodyImu b = lift_imu(in.acc.ax_mps2, in.acc.ay_mps2, 0.5 * (in.roll_rad + roll_prev_),
                               0.5 * (in.pitch_rad + pitch_prev_), roll_rate, pitch_rate, p.gravity_mps2);
    wx_ = b.wx_radps, wy_ = b.wy_radps;
    imu.acc_g.x = static_cast<float>(b.fx_mps2 / p.gravity_mps2);  // the sensors task's units: g ...
    imu.acc_g.y = static_cast<float>(b.fy_mps2 / p.gravity_mps2);
    imu.acc_g.z = static_cast<float>(b.fz_mps2 / p.gravity_mps2);
    imu.gyro_dps.x = static_cast<float>(b.wx_radps * kRadToDeg);  // ... and deg/s
    imu.gyro_dps.y = static_cast<float>(b.wy_radps * kRadToDeg);
    imu.gyro_dps.z = static_cast<float>(b.wz_radps * kRadToDeg);
  }
  roll_prev_ = in.roll_rad, pitch_prev_ = in.pitch_rad;

  std::lock_guard<std::mutex> lock(upstream_lock());
  // The task's loops of each millisecond since the last tick: the sensors task pushes an IMU
  // sample every millisecond (here the tick's mean in each), dequeued after that loop's prediction;
  // the other measurements arrive at this tick.
  for (uint32_t ms = last_ms_ + 1; ms < now_ms; ++ms) {
    f_.loop_begin(ms);
    if (have_imu) f_.imu(imu);
    f_.loop_end(ms);
  }
  f_.loop_begin(now_ms);
  if (have_imu) f_.imu(imu);
  last_ms_ = now_ms;
  apply_queue();  // the responder's halves queued since the last loop

  if (in.tdoa) {  // anchors at the held height (2-D world); distanceDiff = |p - a1| - |p - a0|
    const Point2& ai = p.anchors[static_cast<size_t>(in.tdoa->anchor_i)];
    const Point2& aj = p.anchors[static_cast<size_t>(in.tdoa->anchor_j)];
    tdoaMeasurement_t m{};
    m.anchorPositions[0].x = static_cast<float>(ai.x_m), m.anchorPositions[0].y = static_cast<float>(ai.y_m);
    m.anchorPositions[0].z = static_cast<float>(h);
    m.anchorPositions[1].x = static_cast<float>(aj.x_m), m.anchorPositions[1].y = static_cast<float>(aj.y_m);
    m.anchorPositions[1].z = static_cast<float>(h);
    m.anchorIds[0] = static_cast<uint8_t>(in.tdoa->anchor_i), m.anchorIds[1] = static_cast<uint8_t>(in.tdoa->anchor_j);
    m.distanceDiff = static_cast<float>(in.tdoa->d_m);
    m.stdDev = static_cast<float>(p.ekf_sigma_tdoa_m);
    const bool ok = f_.tdoa(m, now_ms);
    ++(ok ? c.tdoa_applied : c.tdoa_rejected);
    if (events)
      events->push_back({in.tick, MeasurementEvent::kTdoa, id_, in.tdoa->anchor_i, in.tdoa->anchor_j, in.tdoa->d_m,
                         p.ekf_sigma_tdoa_m * p.ekf_sigma_tdoa_m, ok});
  }

  // ToF: the Flowdeck's reading when flow = on, else the drone's VL53L1x drawn here at its rate; either
  // way the range the tilted sensor reports (lift.h: the Flowdeck model's reading is the height).
  bool tof = false;
  double tof_m = 0;
  if (s.flow) {
    tof = in.tof_new && in.tof_valid;
    tof_m = tof_range_m(in.tof_height_m, in.roll_rad, in.pitch_rad);
  } else if (in.tick % s.ticks_per_tof == 0) {
    tof = true;
    tof_m = tof_range_m(h, in.roll_rad, in.pitch_rad) + tof_rng_.normal(tof_sigma_m(h));
  }
  if (tof) {
    tofMeasurement_t m{};
    m.distance = static_cast<float>(tof_m);
    m.stdDev = static_cast<float>(tof_sigma_m(tof_m));  // upstream zranger2's model of its own noise
    f_.tof(m);
  }

  if (in.flow) {  // the counts with the rotation the sensor sees (the simulator's counts leave it out)
    if (!in.tof_valid) {
      ++c.flow_dropped;
    } else {
      const double k = counts_per_rad() * in.flow->frame_s;
      flowMeasurement_t m{};
      m.dpixelx = static_cast<float>(in.flow->count_x - k * wy_);
      m.dpixely = static_cast<float>(in.flow->count_y + k * wx_);
      m.stdDevX = m.stdDevY = static_cast<float>(p.ekf_flow_sigma_counts);
      m.dt = static_cast<float>(in.flow->frame_s);
      f_.flow(m);
      ++c.flow_applied;
    }
  }

  if (pw_ && in.twr) {  // deck B's pairwise Reports: our halves into the queue, applied in this loop
    for (const TwrDelivery& d : *in.twr) {
      const int peer = finish(s, d, in.tick, c, events);
      if (peer >= 0) last_peer = peer;
    }
    apply_queue();
  } else if (in.twr && !in.twr->empty()) {  // deck B: getEstimate, then uwb_range_step per range, as the image
    uwb_scheme_t scheme = UWB_SCHEME_OFF;
    uwb_scheme_from_name(s.scheme_name().c_str(), &scheme);
    const bool ci = s.scheme->covariance_intersection;  // deck B's scheme 5
    for (const TwrDelivery& d : *in.twr) {
      const CfState now = f_.state();
      const uwb_pos_estimate_t self{now.S[0], now.S[1], now.P[0], now.P[1], now.P[10]};
      uwb_peer_msg_t peer{};
      peer.sender_id = static_cast<uint8_t>(d.sender);
      peer.x_m = static_cast<float>(d.peer_x_m), peer.y_m = static_cast<float>(d.peer_y_m);
      peer.pxx_m2 = static_cast<float>(d.peer_pxx), peer.pxy_m2 = static_cast<float>(d.peer_pxy);
      peer.pyy_m2 = static_cast<float>(d.peer_pyy);
      peer.flags = UWB_PEER_MSG_FLAG_POS_VALID | UWB_PEER_MSG_FLAG_COV_VALID;
      distanceMeasurement_t dist{};
      uwb_range_meas_t meas{};
      float cov_scale = 1.0f;
      const uwb_step_result_t r =
          ci ? uwb_range_step_ci(static_cast<float>(d.range_m), static_cast<float>(p.ekf_sigma_twr_m), &self, now.S[2],
                                 &peer, &dist, &meas, &cov_scale)
             : uwb_range_step(scheme, static_cast<float>(d.range_m), static_cast<float>(p.ekf_sigma_twr_m), &self,
                              now.S[2], &peer, &dist, &meas, nullptr);
      if (r != UWB_STEP_FUSED) {
        ++c.twr_skipped;
        if (events) events->push_back({in.tick, MeasurementEvent::kTwr, id_, d.sender, id_, d.range_m, 0.0, false});
        continue;
      }
      if (ci) f_.distance_scaled(dist, cov_scale);  // the distance, then P <- P / omega
      else f_.distance(dist);                       // upstream's distance update has no gate
      ++c.twr_applied;
      last_peer = d.sender;
      if (events)
        events->push_back({in.tick, MeasurementEvent::kTwr, id_, d.sender, id_, meas.z_m, meas.r_m2, true});
    }
  }

  f_.loop_end(now_ms);
  st_ = f_.state();
  st_ms_ = now_ms;
  return last_peer;
}

void CrazyflieEstimator::view(Ekf::Vec& x, Ekf::Mat& P) const {
  const CfState& s = st_;
  double vx, vy;
  world_velocity(s, vx, vy);
  x << s.S[0], s.S[1], vx, vy, 0, 0;
  // The covariance of (x, y, R[0, :] v_b, R[1, :] v_b): J P J^T with J = [I2 0 0; 0 R[0:2, :] 0], written
  // out over the states it touches (it runs at every EKF tick).
  auto p = [&s](int i, int j) { return static_cast<double>(s.P[static_cast<size_t>(9 * i + j)]); };
  const double r[2][3] = {{s.R[0], s.R[1], s.R[2]}, {s.R[3], s.R[4], s.R[5]}};
  double pv[2][3], vv[2][3];  // P[pos, v_b] and R[0:2, :] P[v_b, v_b]
  for (int a = 0; a < 2; ++a)
    for (int k = 0; k < 3; ++k) {
      pv[a][k] = p(a, 3 + k);
      vv[a][k] = r[a][0] * p(3, 3 + k) + r[a][1] * p(4, 3 + k) + r[a][2] * p(5, 3 + k);
    }
  P.setZero();
  P(0, 0) = p(0, 0), P(0, 1) = P(1, 0) = p(0, 1), P(1, 1) = p(1, 1);
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      P(a, 2 + b) = P(2 + b, a) = pv[a][0] * r[b][0] + pv[a][1] * r[b][1] + pv[a][2] * r[b][2];
      P(2 + a, 2 + b) = vv[a][0] * r[b][0] + vv[a][1] * r[b][1] + vv[a][2] * r[b][2];
    }
  P(4, 4) = P(5, 5) = 1e-12;  // no bias state: a tiny variance keeps the view positive definite
}

}  // namespace uwbsim::crazyflie
