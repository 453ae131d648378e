// Keeps the run's measurements from the tape for the smoother and turns its solution into metrics (SPEC 5.3, 6).
#include "smoother_reference.h"

#include <cmath>
#include <stdexcept>

#include "../../radio/twr_noise.h"

namespace uwbsim {

SmootherReference::SmootherReference(const Scenario& s, const std::vector<Ekf>& initial) : s_(s) {
  const int n = s.n_agents();
  prob_.agents = n;
  prob_.q = EkfNoise::from(s.prefs);
  for (int i = 0; i < n; ++i) {
    const Ekf& e = initial[static_cast<size_t>(i)];
    // The prior of the oracle (Reference): the filter's x0 with zero bias and its diagonal P0.
    for (double v : {e.px(), e.py(), e.vx(), e.vy(), 0.0, 0.0}) prob_.x0.push_back(v);
    for (int c : {0, 2, 4}) prob_.sigma0.push_back(std::sqrt(e.P()(c, c)));
  }
}

void SmootherReference::epoch(const SwarmTape& tape) {
  const Params& p = s_.prefs;
  const int n = s_.n_agents();
  const size_t ticks = tape[0]->size();
  for (int i = 1; i < n; ++i)
    if (tape[static_cast<size_t>(i)]->size() != ticks) throw std::logic_error("smoother: agents out of step");
  // NEES samples every sim_hz / smoother_nees_hz ticks (a multiple of the EKF period: ekf_hz % nees_hz == 0).
  const int64_t every = p.sim_hz / p.smoother_nees_hz;
  // The oracle's noise model (Reference): TDOA with the filters' ekf_sigma_tdoa_m, a range with the true law's sd.
  const double sd_twr_m = twr_noise_law(p).sd_m();
  const double r_tdoa = p.ekf_sigma_tdoa_m * p.ekf_sigma_tdoa_m, r_twr = sd_twr_m * sd_twr_m;
  auto input = [&tape](int i, size_t e) -> const EstimatorInput& { return (*tape[static_cast<size_t>(i)])[e].input; };
  for (size_t e = 0; e < ticks; ++e) {
    for (int i = 0; i < n; ++i) {
      const EstimatorInput& t = input(i, e);
      prob_.steps.push_back({t.ax_mps2, t.ay_mps2, t.dt_s});
      truth_.push_back(t.truth.x_m);
      truth_.push_back(t.truth.y_m);
    }
    // The order of the joint filter's updates (JointFilter::step): TDOA of every agent, then every range.
    for (int i = 0; i < n; ++i) {
      const EstimatorInput& t = input(i, e);
      if (!t.tdoa) continue;
      const Point2& ai = p.anchors[static_cast<size_t>(t.tdoa_pair.anchor_i)];
      const Point2& aj = p.anchors[static_cast<size_t>(t.tdoa_pair.anchor_j)];
      SmootherMeasurement m;
      m.kind = SmootherMeasurement::Kind::kTdoa;
      m.agent = i;
      m.a[0] = ai.x_m;
      m.a[1] = ai.y_m;
      m.a[2] = aj.x_m;
      m.a[3] = aj.y_m;
      m.z = t.tdoa_pair.d_m;
      m.r = r_tdoa;
      prob_.meas.push_back(m);
    }
    for (int i = 0; i < n; ++i)
      for (const TwrDelivery& d : input(i, e).twr) {
        SmootherMeasurement m;
        m.kind = SmootherMeasurement::Kind::kRange;
        m.agent = i;
        m.peer = d.sender;
        m.z = d.range_m;
        m.r = r_twr;
        prob_.meas.push_back(m);
      }
    prob_.end_tick(input(0, e).tick % every == 0);
  }
}

void SmootherReference::fill(RunResult& r) const {
  const Params& p = s_.prefs;
  const int n = s_.n_agents();
  SmootherOptions o;
  o.max_iterations = p.smoother_iterations;
  const SmootherSolution sol = smooth(prob_, o);
  const int m = SmootherProblem::kB * n;
  std::vector<double> e2(static_cast<size_t>(n), 0.0), nees(static_cast<size_t>(n), 0.0);
  std::vector<int64_t> ns(static_cast<size_t>(n), 0), nc(static_cast<size_t>(n), 0);
  size_t cov = 0;
  for (size_t e = 0; e < prob_.ticks(); ++e) {
    for (int i = 0; i < n; ++i) {
      const size_t k = e * n + i;
      const double ex = truth_[2 * k] - sol.x[e * m + SmootherProblem::kB * i];
      const double ey = truth_[2 * k + 1] - sol.x[e * m + SmootherProblem::kB * i + 1];
      e2[i] += ex * ex + ey * ey;
      ++ns[i];
      if (!prob_.covariance_tick[e]) continue;
      const double* c = &sol.pos_cov[(cov * n + i) * 3];
      const double det = c[0] * c[2] - c[1] * c[1];
      if (!(c[0] > 0 && det > 0) || !std::isfinite(det))  // a marginal of a PD information matrix is PD
        throw std::runtime_error("smoother: the smoothed position covariance of agent " + std::to_string(i) +
                                 " at tick " + std::to_string(e) + " is not positive definite");
      nees[i] += (c[2] * ex * ex - 2 * c[1] * ex * ey + c[0] * ey * ey) / det;
      ++nc[i];
    }
    cov += prob_.covariance_tick[e];
  }
  double se2 = 0, snees = 0;
  int64_t sn = 0, sc = 0;
  for (int i = 0; i < n; ++i) {
    AgentResult& a = r.per_agent[static_cast<size_t>(i)];
    a.smoother_rmse_m = ns[i] ? std::sqrt(e2[i] / ns[i]) : 0;
    a.smoother_nees = nc[i] ? nees[i] / nc[i] : 0;
    se2 += e2[i];
    snees += nees[i];
    sn += ns[i];
    sc += nc[i];
  }
  r.smoother = true;
  r.smoother_rmse_m = sn ? std::sqrt(se2 / sn) : 0;
  r.smoother_nees = sc ? snees / sc : 0;
  r.smoother_iterations = sol.iterations;
  r.smoother_converged = sol.converged;
  r.smoother_dropped = sol.dropped;
}

}  // namespace uwbsim
