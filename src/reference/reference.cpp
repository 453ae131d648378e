// The oracle (the joint filter on the tape) and the PCRB on the recorded measurement stream (SPEC 5.1).
#include "reference.h"

#include <cmath>
#include <stdexcept>

#include "../radio/twr_noise.h"

namespace uwbsim {

Reference::Reference(const Scenario& s, const std::vector<Ekf>& initial)
    // The oracle knows the sensor: R = the generator's range variance (sigma_twr^2, or its tailed law's,
    // src/radio/twr_noise.h) for a range (the schemes' own R is theirs);
    // TDOA and the gate are the agents' filter's (ekf_sigma_tdoa_m, gate_sigma), so only the fusion differs.
    : s_(s),
      twr_sd_m_(twr_noise_law(s.prefs).sd_m()),
      joint_(s, initial, twr_sd_m_ * twr_sd_m_),
      bound_(s.n_agents()),
      q_true_(Pcrb::true_noise(s.prefs)),
      err_(static_cast<size_t>(s.n_agents())),
      inputs_(static_cast<size_t>(s.n_agents())) {
  bound_.init_from(s.prefs);
}

void Reference::epoch(const SwarmTape& tape) {
  const Params& p = s_.prefs;
  const int n = s_.n_agents();
  const size_t ticks = tape[0]->size();
  for (int i = 1; i < n; ++i)
    if (tape[static_cast<size_t>(i)]->size() != ticks) throw std::logic_error("reference: agents out of step");
  for (size_t e = 0; e < ticks; ++e) {
    for (int i = 0; i < n; ++i) inputs_[static_cast<size_t>(i)] = &(*tape[static_cast<size_t>(i)])[e].input;
    joint_.step(inputs_, nullptr);  // the oracle: the joint filter on the tape
    // The bound along the true trajectory with the measurements actually received.
    for (int i = 0; i < n; ++i) {
      const EstimatorInput& t = *inputs_[static_cast<size_t>(i)];
      if (t.dt_s > 0) bound_.predict(i, t.dt_s, q_true_);
    }
    for (int i = 0; i < n; ++i) {
      const EstimatorInput& t = *inputs_[static_cast<size_t>(i)];
      if (!t.tdoa) continue;
      const Point2& ai = p.anchors[static_cast<size_t>(t.tdoa_pair.anchor_i)];
      const Point2& aj = p.anchors[static_cast<size_t>(t.tdoa_pair.anchor_j)];
      bound_.add_tdoa(i, t.truth.x_m, t.truth.y_m, ai.x_m, ai.y_m, aj.x_m, aj.y_m, p.sigma_tdoa_m);
    }
    for (int i = 0; i < n; ++i) {
      const EstimatorInput& t = *inputs_[static_cast<size_t>(i)];
      for (const TwrDelivery& m : t.twr) {
        const Kinematics& tj = inputs_[static_cast<size_t>(m.sender)]->truth;
        bound_.add_range(i, m.sender, t.truth.x_m, t.truth.y_m, tj.x_m, tj.y_m, twr_sd_m_);
      }
    }
    // Metrics (SPEC 6) of the oracle at the same samples as the agents', and the bound beside them.
    const CentralEkf& f = joint_.filter();
    for (int i = 0; i < n; ++i) {
      const Kinematics& t = inputs_[static_cast<size_t>(i)]->truth;
      err_[static_cast<size_t>(i)].add(t.x_m - f.px(i), t.y_m - f.py(i), f.pxx(i), f.pxy(i), f.pyy(i));
    }
    bound_.sample();
  }
}

void Reference::fill(RunResult& r) const {
  r.oracle = true;
  ErrorStats all;
  for (int i = 0; i < s_.n_agents(); ++i) {
    const ErrorStats& e = err_[static_cast<size_t>(i)];
    AgentResult& a = r.per_agent[static_cast<size_t>(i)];
    a.oracle_rmse_m = e.rmse_m();
    a.oracle_nees = e.nees();
    a.bound_m = bound_.bound_m(i);
    a.rmse_over_bound = a.bound_m > 0 ? a.rmse_m / a.bound_m : 0;
    all.sum_e2 += e.sum_e2;
    all.sum_nees += e.sum_nees;
    all.samples += e.samples;
  }
  r.oracle_rmse_m = all.rmse_m();
  r.oracle_nees = all.nees();
  r.bound_m = bound_.swarm_bound_m();
  r.rmse_over_bound = r.bound_m > 0 ? r.rmse_m / r.bound_m : 0;
  r.oracle_rejected = joint_.rejected();
}

}  // namespace uwbsim
