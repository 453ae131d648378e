#include "uwbsim.h"

#include <cmath>

#include "../../adversary/adversary.h"
#include "../../radio/channel/channel.h"
#include "uwbsim/measurement.h"

namespace uwbsim {

namespace {

// robust=nlos_map: the channel's prior on a measurement's NLOS excess, for the links the estimate
// predicts blocked by the surveyed obstacles (src/estimator/robust.h); none in any other mode.
NlosPrior map_prior(const channel::Channel::ErrorPrior& e) { return {e.mean_m, e.variance_m2, e.nlos}; }
bool map_aware(const Scenario& s) { return s.robust->mode == RobustMode::kNlosMap && s.channel; }

// A TDOA pair into `ekf` (SPEC 4) by the plain or the robust update; true if applied.
bool filter_tdoa(const Scenario& s, Ekf& ekf, int anchor_i, int anchor_j, double d_m, RobustState& st, RobustCounts& c,
                 TdoaRecovery& rec) {
  const Params& p = s.prefs;
  const Point2& ai = p.anchors[static_cast<size_t>(anchor_i)];
  const Point2& aj = p.anchors[static_cast<size_t>(anchor_j)];
  if (s.robust->mode == RobustMode::kOff)
    return mm_tdoa_update(ekf, ai.x_m, ai.y_m, aj.x_m, aj.y_m, d_m, p.ekf_sigma_tdoa_m, p.gate_sigma, 0.0, 0.0,
                          p.ekf_tdoa_iterations, anchor_i, anchor_j, &rec) == UpdateOutcome::kApplied;
  const auto m = mm_tdoa(ekf.x(), ai.x_m, ai.y_m, aj.x_m, aj.y_m, d_m, p.ekf_sigma_tdoa_m);
  const NlosPrior map = map_aware(s) ? map_prior(s.channel->tdoa_error_prior({ekf.px(), ekf.py()}, ai, aj)) : NlosPrior{};
  return m && robust_update(ekf, *m, 0.0, *s.robust, st, c, robust_nlos_prior(*s.robust, map)) == UpdateOutcome::kApplied;
}

enum class TwrOutcome { kSkipped, kApplied, kRejected };
// A peer range through the scheme (SPEC 5) into `ekf` (SPEC 4), plain or robust; `z`, `r` get what the
// filter was given.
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
  auto m = mm_twr(ekf.x(), d.peer_x_m, d.peer_y_m, z, r);
  double omega = 1.0;
  if (m && s.scheme->covariance_intersection) {  // scheme ci: R in the intersection's Kalman form, P / omega after
    // The TWR noise the filter is told is the range's fresh part; the NLOS prior's variance (a link's excess
    // persists) counts with the peer's, of unknown correlation.
    const auto w = mm_twr_ci(ekf, *m, s.prefs.ekf_sigma_twr_m * s.prefs.ekf_sigma_twr_m);
    if (!w) return TwrOutcome::kSkipped;
    omega = *w;
    r = m->r;
  }
  bool ok;
  if (s.robust->mode == RobustMode::kOff) {  // mm_twr_update's two steps, so that ci can change R between them
    ok = m && ekf.update(m->innovation, m->H, m->r, s.prefs.gate_sigma) == UpdateOutcome::kApplied;
  } else {
    NlosPrior counted;  // the prior is already in z and r; only its flag is passed on, for the count
    counted.nlos = prior.nlos;
    ok = m && robust_update(ekf, *m, 0.0, *s.robust, st, c, counted) == UpdateOutcome::kApplied;
  }
  if (ok && omega < 1.0) ekf.inflate_covariance(1.0 / omega);
  return ok ? TwrOutcome::kApplied : TwrOutcome::kRejected;
}

}  // namespace

Ekf initial_ekf(const EstimatorStart& st) {
  Ekf e;
  e.init(st.x_m, st.y_m, st.vx_mps, st.vy_mps, st.sigma_pos_m, st.sigma_vel_mps, st.sigma_bias_mps2);
  return e;
}

namespace {
// The TDOA errors that persist, as the filter is told them (ekf_link_bias_*, ekf_anchor_offset_sigma_m;
// docs/errors.md): no consider state unless one of the two spreads is set.
Ekf uwbsim_ekf(const Scenario& s, const EstimatorStart& st) {
  Ekf e = initial_ekf(st);
  e.set_consider(ConsiderModel::from(s.prefs, static_cast<int>(s.prefs.anchors.size())));
  return e;
}
}  // namespace

UwbsimEstimator::UwbsimEstimator(const Scenario& s, int agent, const EstimatorStart& st)
    : s_(s), id_(agent), ekf_(uwbsim_ekf(s, st)), q_(EkfNoise::from(s.prefs)) {
  tdoa_recovery_.sigma = s.prefs.ekf_tdoa_recover_sigma;
  tdoa_recovery_.after = s.prefs.ekf_tdoa_recover_after;
  if (s.ranging && s.scheme->cross_covariance) pairwise_init(s, agent, pw_);
}

void UwbsimEstimator::step(const EstimatorInput& in, EstimatorBooks& b) {
  if (in.dt_s > 0) {
    ekf_.predict(in.ax_mps2, in.ay_mps2, in.dt_s, q_);
    if (pw_.on) pairwise_predict(pw_, in.dt_s);  // sigma <- F sigma
  }
  if (in.tdoa) tdoa(in, b);
  if (s_.flow) flow(in, b);
  for (const TwrDelivery& d : in.twr) twr(in, d, b);
  // ekf_tdoa_recover_sigma (robust=off only) counts with the robust modes' rejections and recoveries
  b.counts.robust_rejected = static_cast<int64_t>(robust_counts_.rejected) + tdoa_recovery_.rejected;
  b.counts.robust_downweighted = static_cast<int64_t>(robust_counts_.downweighted);
  b.counts.robust_recovered = static_cast<int64_t>(robust_counts_.recovered) + tdoa_recovery_.widened;
}

// The freshest TDOA pair into the filter at its update slot (SPEC 3.5, 4).
void UwbsimEstimator::tdoa(const EstimatorInput& in, EstimatorBooks& b) {
  const Params& p = s_.prefs;
  const TdoaPair& pr = in.tdoa_pair;
  const Point2& ai = p.anchors[static_cast<size_t>(pr.anchor_i)];
  const Point2& aj = p.anchors[static_cast<size_t>(pr.anchor_j)];
  const PairwisePrior pw_prior =
      pw_.on ? pairwise_prior(pw_, ekf_, mm_tdoa(ekf_.x(), ai.x_m, ai.y_m, aj.x_m, aj.y_m, pr.d_m, p.ekf_sigma_tdoa_m))
             : PairwisePrior{};
  const bool ok = filter_tdoa(s_, ekf_, pr.anchor_i, pr.anchor_j, pr.d_m, robust_tdoa_, robust_counts_, tdoa_recovery_);
  if (ok) pairwise_applied(pw_, pw_prior);  // sigma <- (I - K H) sigma
  ++(ok ? b.counts.tdoa_applied : b.counts.tdoa_rejected);
  if (b.events)
    b.events->push_back({in.tick, MeasurementEvent::kTdoa, id_, pr.anchor_i, pr.anchor_j, pr.d_m,
                         p.ekf_sigma_tdoa_m * p.ekf_sigma_tdoa_m, ok});
}

// The latest Flowdeck frame into the filter (issue 15, mm_flow.cpp): one scalar update per axis at the
// latest ToF height. A frame is dropped (and counted) while there is no valid height.
void UwbsimEstimator::flow(const EstimatorInput& in, EstimatorBooks& b) {
  if (!in.flow) return;
  if (!in.tof_valid) {
    ++b.counts.flow_dropped;
    return;
  }
  const Params& p = s_.prefs;
  const FlowReading& f = in.flow_frame;
  const double z = in.tof_height_m, sz = tof_sigma_m(z), sc = p.ekf_flow_sigma_counts;
  const bool ok_x = mm_flow_update(ekf_, 0, f.count_x, f.frame_s, z, sc, sz, p.gate_sigma) == UpdateOutcome::kApplied;
  const bool ok_y = mm_flow_update(ekf_, 1, f.count_y, f.frame_s, z, sc, sz, p.gate_sigma) == UpdateOutcome::kApplied;
  ++(ok_x && ok_y ? b.counts.flow_applied : b.counts.flow_rejected);
}

// A TWR range through the scheme (SPEC 5) into the filter (SPEC 4).
void UwbsimEstimator::twr(const EstimatorInput& in, const TwrDelivery& d, EstimatorBooks& b) {
  const int64_t t = in.tick;
  AgentResult& c = b.counts;
  auto event = [&](double z, double r, bool ok) {
    if (b.events) b.events->push_back({t, MeasurementEvent::kTwr, id_, d.sender, id_, z, r, ok});
  };
  if (pw_.on) {  // pairwise: our half of the joint update the responder already applied
    const bool ok = pairwise_finish(s_, pw_, ekf_, d, c, b.check, t);
    if (ok) b.last_peer = d.sender;
    event(d.range_m, 0.0, ok);
    return;
  }
  if (s_.peer_check->on) {  // issue 24: tested before the scheme weighs it; an excluded peer's range is not fused
    const double nis = peer_nis(d.range_m, s_.prefs.ekf_sigma_twr_m, ekf_.px(), ekf_.py(), ekf_.pxx(), ekf_.pxy(),
                                ekf_.pyy(), d.peer_x_m, d.peer_y_m, d.peer_pxx, d.peer_pxy, d.peer_pyy);
    if (!peer_check(*s_.peer_check, b.check, d.sender, t, s_.prefs.sim_hz, nis)) {
      ++c.twr_excluded;
      event(d.range_m, 0.0, false);
      return;
    }
  }
  double z = 0, r = 0;
  const TwrOutcome o = filter_twr(s_, ekf_, d, robust_twr_, robust_counts_, z, r);
  if (o == TwrOutcome::kSkipped) {
    ++c.twr_skipped;
    event(d.range_m, 0.0, false);
    return;
  }
  const bool ok = o == TwrOutcome::kApplied;
  if (ok) {
    ++c.twr_applied;
    if (s_.adversary->involves(d.sender)) ++c.twr_fused_adversary;
    b.last_peer = d.sender;
  } else {
    ++c.twr_rejected;
  }
  event(z, r, ok);
}

bool UwbsimEstimator::begin_request(TwrRequest& req) { return !pw_.on || pairwise_begin(s_, pw_, ekf_, id_, req); }

TwrRefusal UwbsimEstimator::respond(const TwrRequest& r, TwrRefusal why, TwrDelivery& d, EstimatorBooks& books,
                                    NoReply& requester_aborts) {
  if (!pw_.on) return why;
  int abort = 0;
  const TwrRefusal out = pairwise_respond(s_, pw_, ekf_, books.counts, books.check, r, why, d, abort);
  requester_aborts = abort ? NoReply::kMaybeApplied : NoReply::kNotApplied;
  return out;
}

void UwbsimEstimator::no_reply(NoReply how) {
  if (pw_.on) pairwise_no_reply(pw_, how == NoReply::kMaybeApplied ? 1 : 0);
}

void uwbsim_register_estimator_uwbsim(PluginRegistry& r) {
  EstimatorPlugin e;
  e.name = "uwbsim";
  e.what = "the project's 6-state EKF [p, v, b] (SPEC 4) with the scheme's updates (SPEC 5)";
  e.make = [](const Scenario& s, int agent, const EstimatorStart& st) -> std::unique_ptr<AgentEstimator> {
    return std::make_unique<UwbsimEstimator>(s, agent, st);
  };
  r.estimators[e.name] = std::move(e);
}

}  // namespace uwbsim
