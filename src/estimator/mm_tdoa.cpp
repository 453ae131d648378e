#include <cmath>

#include "uwbsim/geometry.h"

#include "uwbsim/measurement.h"

namespace uwbsim {

UpdateOutcome mm_tdoa_update(Ekf& ekf, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m, double d_m,
                             double sigma_m, double gate_sigma) {
  const double dxj = ekf.px() - aj_x_m, dyj = ekf.py() - aj_y_m;
  const double dxi = ekf.px() - ai_x_m, dyi = ekf.py() - ai_y_m;
  const double rj = distance_m(dxj, dyj), ri = distance_m(dxi, dyi);
  if (rj < 1e-9 || ri < 1e-9) return UpdateOutcome::kRejected;  // on an anchor: gradient undefined
  // h = |p - a_j| - |p - a_i|,  H = (p - a_j)/|p - a_j| - (p - a_i)/|p - a_i|
  const double h = rj - ri;
  const double hx = dxj / rj - dxi / ri, hy = dyj / rj - dyi / ri;
  return ekf.update_position_scalar(d_m - h, hx, hy, sigma_m * sigma_m, gate_sigma);
}

}  // namespace uwbsim
