// TDOA measurement model (SPEC 4, 3.7): h = |p - a_j| - |p - a_i| in 3-D ("2.5-D"): the tag flies at a
// known height, dz = z_tag - z_anchor per anchor, and H is taken with respect to (x, y) only. With every
// anchor at the tag's height (dz = 0) the sums below are today's 2-D ones bit for bit (+ 0.0 changes no sum).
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

UpdateOutcome mm_tdoa_update(Ekf& ekf, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m, double d_m,
                             double sigma_m, double gate_sigma, double dz_i_m, double dz_j_m) {
  const auto m = mm_tdoa(ekf.x(), ai_x_m, ai_y_m, aj_x_m, aj_y_m, d_m, sigma_m, dz_i_m, dz_j_m);
  return m ? ekf.update(m->innovation, m->H, m->r, gate_sigma) : UpdateOutcome::kRejected;
}

}  // namespace uwbsim
