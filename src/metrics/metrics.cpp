#include "metrics.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "uwbsim/error.h"

#include "trace_hash.h"

namespace uwbsim {

void ErrorStats::add(double ex, double ey, double pxx, double pxy, double pyy) {
  const double det = pxx * pyy - pxy * pxy;
  sum_e2 += ex * ex + ey * ey;
  sum_nees += (pyy * ex * ex - 2 * pxy * ex * ey + pxx * ey * ey) / det;  // e^T P^-1 e for a 2x2 P
  ++samples;
}

void report_divergence(const Scenario& s, int agent, int64_t tick, double x_m, double y_m, double est_x_m, double est_y_m,
                       double pxx, double pxy, double pyy) {
  const double v[7] = {x_m, y_m, est_x_m, est_y_m, pxx, pxy, pyy};
  bool finite = true;
  for (double d : v) finite = finite && std::isfinite(d);
  const Params& p = s.prefs;
  const bool pd = pxx > 0 && pyy > 0 && pxx * pyy - pxy * pxy > 0;
  // A finite state with a covariance that is not positive definite is as often the estimator's numerics
  // (the drone's float filter in limited coverage, docs/results.md) as the gains: the message names both.
  const std::string cause = (!finite || pd) ? "the closed loop is unstable"
                                            : "the covariance of estimator=" + p.estimator +
                                                  " went wrong (its numerics), or the closed loop is unstable";
  char b[640];
  std::snprintf(b, sizeof b,
                "the run diverged: agent %d at t = %.3f s has %s (true position (%.3g, %.3g) m, estimate (%.3g, %.3g) m); "
                "%s with att_kp=%g att_kd=%g att_ki=%g pos_kp=%g pos_kd=%g pos_ki=%g",
                agent, static_cast<double>(tick) / p.sim_hz,
                !finite ? "a state that is not a finite number"
                : pd    ? "left any hall (beyond 100 km)"
                        : "a covariance that is not positive definite",
                x_m, y_m, est_x_m, est_y_m, cause.c_str(), p.att_kp, p.att_kd, p.att_ki, p.pos_kp, p.pos_kd, p.pos_ki);
  throw RunDiverged(b);
}

double ErrorStats::rmse_m() const { return samples ? std::sqrt(sum_e2 / samples) : 0; }
double ErrorStats::nees() const { return samples ? sum_nees / samples : 0; }

RunResult finish_results(const Scenario& s, const std::vector<AgentTotals>& agents) {
  const Params& p = s.prefs;
  RunResult r;
  r.agents = p.agents;
  r.scheme = p.scheme;
  r.coverage = p.coverage;
  r.engine = engine_name(s.engine);
  r.ranging_hz = p.ranging_hz;
  r.seed = p.seed;
  r.sim_time_s = static_cast<double>(s.total_ticks) / p.sim_hz;
  ErrorStats all;
  uint64_t h = kFnvOffset;
  for (const AgentTotals& a : agents) {
    AgentResult ar = a.counts;
    ar.samples = a.errors.samples;
    ar.rmse_m = a.errors.rmse_m();
    ar.nees = a.errors.nees();
    all.sum_e2 += a.errors.sum_e2;
    all.sum_nees += a.errors.sum_nees;
    all.samples += a.errors.samples;
    r.rejected_updates += ar.tdoa_rejected + ar.twr_rejected;
    hash_word(h, a.trace);  // fold the per-agent trace hashes in id order
    r.per_agent.push_back(ar);
  }
  r.rmse_m = all.rmse_m();
  r.nees = all.nees();
  for (const AgentGroup& g : s.groups) {
    ErrorStats ge;
    for (int id : g.ids) {
      const ErrorStats& e = agents[static_cast<size_t>(id)].errors;
      ge.sum_e2 += e.sum_e2;
      ge.sum_nees += e.sum_nees;
      ge.samples += e.samples;
    }
    r.groups.push_back({g.name, g.ids, ge.rmse_m(), ge.nees()});
  }
  r.trace_hash = h;
  return r;
}

}  // namespace uwbsim
