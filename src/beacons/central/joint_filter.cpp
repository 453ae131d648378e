#include "joint_filter.h"

#include <cmath>

#include "../../adversary/peer_check.h"

namespace uwbsim {

JointFilter::JointFilter(const Scenario& s, const std::vector<Ekf>& initial, double r_twr_m2)
    : s_(s), f_(s.n_agents()), q_(EkfNoise::from(s.prefs)), r_twr_m2_(r_twr_m2) {
  f_.set_iterations(s.prefs.joint_iterations);  // the iterated EKF when joint_iterations > 1 (issue 25)
  f_.set_second_order(s.prefs.joint_second_order == "on");  // the Gaussian second-order updates (issue 25)
  for (int i = 0; i < s.n_agents(); ++i) {
    const Ekf& e = initial[static_cast<size_t>(i)];
    // Each agent's filter starts at x0 with a diagonal P0 (Ekf::init): the joint filter starts from the same.
    f_.init_agent(i, e.px(), e.py(), e.vx(), e.vy(), std::sqrt(e.P()(0, 0)), std::sqrt(e.P()(2, 2)), std::sqrt(e.P()(4, 4)));
  }
}

void JointFilter::step(const std::vector<const EstimatorInput*>& in, std::vector<EstimatorBooks>* books) {
  const Params& p = s_.prefs;
  const int n = static_cast<int>(in.size());
  for (int i = 0; i < n; ++i) {
    const EstimatorInput& e = *in[static_cast<size_t>(i)];
    if (e.dt_s > 0) f_.predict(i, e.ax_mps2, e.ay_mps2, e.dt_s, q_);
  }
  for (int i = 0; i < n; ++i) {
    const EstimatorInput& e = *in[static_cast<size_t>(i)];
    if (!e.tdoa) continue;
    const TdoaPair& pr = e.tdoa_pair;
    const Point2& ai = p.anchors[static_cast<size_t>(pr.anchor_i)];
    const Point2& aj = p.anchors[static_cast<size_t>(pr.anchor_j)];
    const bool ok =
        f_.update_tdoa(i, ai.x_m, ai.y_m, aj.x_m, aj.y_m, pr.d_m, p.ekf_sigma_tdoa_m, p.gate_sigma) == UpdateOutcome::kApplied;
    if (!books) {
      if (!ok) ++rejected_;
      continue;
    }
    EstimatorBooks& b = (*books)[static_cast<size_t>(i)];
    ++(ok ? b.counts.tdoa_applied : b.counts.tdoa_rejected);
    if (b.events)
      b.events->push_back({e.tick, MeasurementEvent::kTdoa, i, pr.anchor_i, pr.anchor_j, pr.d_m,
                           p.ekf_sigma_tdoa_m * p.ekf_sigma_tdoa_m, ok});
  }
  for (int i = 0; i < n; ++i) {
    const EstimatorInput& e = *in[static_cast<size_t>(i)];
    for (const TwrDelivery& d : e.twr) {
      EstimatorBooks* b = books ? &(*books)[static_cast<size_t>(i)] : nullptr;
      auto event = [&](bool ok) {
        if (b && b->events) b->events->push_back({e.tick, MeasurementEvent::kTwr, i, d.sender, i, d.range_m, r_twr_m2_, ok});
      };
      if (b && s_.peer_check->on) {  // issue 24: the same per-peer test on the joint filter's blocks
        const double nis = peer_nis(d.range_m, p.ekf_sigma_twr_m, f_.px(i), f_.py(i), f_.pxx(i), f_.pxy(i), f_.pyy(i),
                                    f_.px(d.sender), f_.py(d.sender), f_.pxx(d.sender), f_.pxy(d.sender), f_.pyy(d.sender));
        if (!peer_check(*s_.peer_check, b->check, d.sender, e.tick, p.sim_hz, nis)) {
          ++b->counts.twr_excluded;
          event(false);
          continue;
        }
      }
      // d = |p_i - p_j| + n: one scalar update of both blocks (H_i = u^T, H_j = -u^T).
      const bool ok = f_.update_range(i, d.sender, d.range_m, r_twr_m2_, p.gate_sigma) == UpdateOutcome::kApplied;
      if (!b) {
        if (!ok) ++rejected_;
        continue;
      }
      if (ok) {
        ++b->counts.twr_applied;
        b->last_peer = d.sender;
      } else {
        ++b->counts.twr_rejected;
      }
      event(ok);
    }
  }
}

}  // namespace uwbsim
