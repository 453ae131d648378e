#include <cmath>

#include "uwbsim/geometry.h"

#include "uwbsim/measurement.h"

namespace uwbsim {

UpdateOutcome mm_twr_update(Ekf& ekf, double peer_x_m, double peer_y_m, double z_m, double r_m2, double gate_sigma) {
  const double dx = ekf.px() - peer_x_m, dy = ekf.py() - peer_y_m;
  const double r = distance_m(dx, dy);
  if (r < 1e-9) return UpdateOutcome::kRejected;
  // h = |p - x_j|, H = (p - x_j)/|p - x_j| (the peer's estimate is the anchor position)
  return ekf.update_position_scalar(z_m - r, dx / r, dy / r, r_m2, gate_sigma);
}

}  // namespace uwbsim
