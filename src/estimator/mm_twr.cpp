// TWR measurement model (SPEC 4): h = |p - x_peer|, the peer's estimate as the anchor position.
#include <algorithm>
#include <cmath>

#include "uwb_scheme.h"
#include "uwbsim/geometry.h"
#include "uwbsim/measurement.h"

namespace uwbsim {

std::optional<ScalarMeasurement> mm_twr(const Ekf::Vec& x, double peer_x_m, double peer_y_m, double z_m, double r_m2) {
  const double dx = x(0) - peer_x_m, dy = x(1) - peer_y_m;
  const double r = distance_m(dx, dy);
  if (r < 1e-9) return std::nullopt;
  // h = |p - x_j|, H = (p - x_j)/|p - x_j|
  ScalarMeasurement m;
  m.innovation = z_m - r;
  m.H(0) = dx / r;
  m.H(1) = dy / r;
  m.r = r_m2;
  return m;
}

std::optional<double> mm_twr_ci(const Ekf& ekf, ScalarMeasurement& m, double var_fresh_m2) {
  const Ekf::Mat& P = ekf.P();
  const double hx = m.H(0), hy = m.H(1);
  const double s_m2 = hx * (P(0, 0) * hx + P(0, 1) * hy) + hy * (P(1, 0) * hx + P(1, 1) * hy);  // h^T P h
  const double omega = uwb_ci_range_var(Ekf::kN, s_m2, var_fresh_m2, &m.r);  // m.r: CU's in, split CI's out
  if (!(omega > 0.0)) return std::nullopt;
  return omega;
}

UpdateOutcome mm_twr_update(Ekf& ekf, double peer_x_m, double peer_y_m, double z_m, double r_m2, double gate_sigma) {
  const auto m = mm_twr(ekf.x(), peer_x_m, peer_y_m, z_m, r_m2);
  return m ? ekf.update(m->innovation, m->H, m->r, gate_sigma) : UpdateOutcome::kRejected;
}

}  // namespace uwbsim
