// TDOA measurement model (SPEC 4, 3.7): h = |p - a_j| - |p - a_i| in 3-D ("2.5-D"): the tag flies at a
// known height, dz = z_tag - z_anchor per anchor, and H is taken with respect to (x, y) only. With every
// anchor at the tag's height (dz = 0) the sums below are today's 2-D ones bit for bit (+ 0.0 changes no sum).
#include <algorithm>
#include <cmath>

#include "uwbsim/measurement.h"

namespace uwbsim {

std::optional<ScalarMeasurement> mm_tdoa(const Ekf::Vec& x, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m,
                                         double d_m, double sigma_m, double dz_i_m, double dz_j_m) {
  const double dxj = x(0) - aj_x_m, dyj = x(1) - aj_y_m;
  const double dxi = x(0) - ai_x_m, dyi = x(1) - ai_y_m;
  const double rj = std::sqrt(dxj * dxj + dyj * dyj + dz_j_m * dz_j_m);
  const double ri = std::sqrt(dxi * dxi + dyi * dyi + dz_i_m * dz_i_m);
  if (rj < 1e-9 || ri < 1e-9) return std::nullopt;  // on an anchor: gradient undefined
  // h = |p - a_j| - |p - a_i|,  H = (p - a_j)/|p - a_j| - (p - a_i)/|p - a_i| over (x, y)
  ScalarMeasurement m;
  m.innovation = d_m - (rj - ri);
  m.H(0) = dxj / rj - dxi / ri;
  m.H(1) = dyj / rj - dyi / ri;
  m.r = sigma_m * sigma_m;
  return m;
}

double tdoa_widen_to(double innovation, double s, const Ekf::Row& H, double recover_sigma) {
  if (!(recover_sigma > 0.0)) return 0.0;
  const double hp2 = H(0) * H(0) + H(1) * H(1);
  const double need = innovation * innovation / (recover_sigma * recover_sigma) - s;  // S' - S that puts nu on it
  return hp2 > 0.0 && need > 0.0 ? need / hp2 : 0.0;
}

UpdateOutcome mm_tdoa_update(Ekf& ekf, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m, double d_m,
                             double sigma_m, double gate_sigma, double dz_i_m, double dz_j_m, int iterations,
                             int anchor_i, int anchor_j, TdoaRecovery* recovery) {
  auto m = mm_tdoa(ekf.x(), ai_x_m, ai_y_m, aj_x_m, aj_y_m, d_m, sigma_m, dz_i_m, dz_j_m);
  if (!m) return UpdateOutcome::kRejected;
  // The pair's persistent errors when told (consider states): u = C h_b^T joins P H^T, q = h_b B h_b^T joins S.
  const bool consider = ekf.considers() && anchor_i >= 0 && anchor_j >= 0;
  Ekf::Vec u = Ekf::Vec::Zero();
  double q = 0.0;
  if (consider) ekf.consider_terms(anchor_i, anchor_j, u, q);
  // The prior's predicted variance of the innovation (with the consider terms when told).
  const auto predicted_s = [&] {
    double s = (m->H * ekf.P() * m->H.transpose())(0, 0);
    if (consider) s = s + 2.0 * (m->H * u)(0, 0) + q;
    return s + m->r;
  };
  if (recovery && recovery->sigma > 0.0) {
    // Why: a blind stretch with peer ranging leaves P centimetres wide around an estimate metres off; the TDOA
    // then returns at tens of sigmas and, with no gate, each update nudges the state by a P-sized step into
    // whatever basin is near (n = 2 swarms of the limited grid: the TDOA set's mirror, a closed loop that flies
    // off). A run of TDOAs beyond what the told errors make (5 sigma: 6e-7 a TDOA) says P is what is wrong; an
    // isolated one is a gross error (the recorded flights have them) and is rejected.
    TdoaRecovery& rc = *recovery;
    const double s0 = predicted_s();
    if (!(s0 > 0.0) || !std::isfinite(m->innovation)) return UpdateOutcome::kRejected;
    if (gate_sigma > 0.0 && m->innovation * m->innovation > gate_sigma * gate_sigma * s0) return UpdateOutcome::kRejected;
    const double beta = tdoa_widen_to(m->innovation, s0, m->H, rc.sigma);
    if (beta > 0.0) {
      if (rc.run < rc.after) {
        ++rc.run;
        ++rc.rejected;
        return UpdateOutcome::kRejected;
      }
      rc.run = 0;
      ++rc.widened;
      ekf.widen_position(beta);
    } else if (m->innovation * m->innovation > rc.sigma * rc.sigma * s0) {
      // beyond the bound but not widenable (H_p = 0): rejected, and not counted as a run
      ++rc.rejected;
      return UpdateOutcome::kRejected;
    } else {
      rc.run = std::max(0, rc.run - 1);
    }
  }
  auto apply = [&](double gate) {
    return consider ? ekf.update_consider(m->innovation, m->H, m->r, anchor_i, anchor_j, gate)
                    : ekf.update(m->innovation, m->H, m->r, gate);
  };
  if (iterations > 1) {
    // Why: after a long blind stretch P is metres wide and one linear step along the hyperbola's gradient
    // overshoots (the estimate leaves the room); relinearising about the iterate finds the update's MAP.
    const Ekf::Vec& x0 = ekf.x();
    const Ekf::Mat& P0 = ekf.P();
    const double s0 = predicted_s();
    if (!(s0 > 0.0) || (gate_sigma > 0.0 && m->innovation * m->innovation > gate_sigma * gate_sigma * s0))
      return UpdateOutcome::kRejected;
    Ekf::Vec xi = x0;
    for (int it = 0; it < iterations; ++it) {
      const auto mi = mm_tdoa(xi, ai_x_m, ai_y_m, aj_x_m, aj_y_m, d_m, sigma_m, dz_i_m, dz_j_m);
      if (!mi) break;  // the iterate sits on an anchor: keep the last good linearisation
      // innovation about the prior: z - h(xi) - H (x0 - xi)
      m = mi;
      m->innovation = mi->innovation - (mi->H * (x0 - xi))(0, 0);
      Ekf::Vec pht;
      double s;
      if (consider) {
        pht = P0 * mi->H.transpose() + u;
        s = (mi->H * P0 * mi->H.transpose())(0, 0) + 2.0 * (mi->H * u)(0, 0) + q + mi->r;
      } else {
        pht = P0 * mi->H.transpose();
        s = (mi->H * pht)(0, 0) + mi->r;
      }
      if (!(s > 0.0)) return UpdateOutcome::kRejected;
      xi = x0 + pht * (m->innovation / s);
    }
    return apply(0.0);
  }
  return apply(gate_sigma);
}

}  // namespace uwbsim
