#include "uwbsim/ekf.h"

#include <cmath>

#include "uwbsim/params.h"

namespace uwbsim {

EkfNoise EkfNoise::from(const Params& p) {
  // The mean of N = sim_hz/ekf_hz independent samples of sigma_a has variance sigma_a^2/N;
  // the model term covers sampling a moving vehicle with a piecewise-constant input.
  const double n = static_cast<double>(p.sim_hz / p.ekf_hz);  // samples per EKF step
  EkfNoise q;
  q.accel_var_per_step_mps2_2 =
      p.ekf_accel_noise_sigma_mps2 * p.ekf_accel_noise_sigma_mps2 / n + p.ekf_accel_model_mps2 * p.ekf_accel_model_mps2;
  q.bias_walk_var_per_s = p.ekf_bias_walk_mps2_sqrt_s * p.ekf_bias_walk_mps2_sqrt_s;
  return q;
}

void Ekf::init(double x_m, double y_m, double vx_mps, double vy_mps, double sigma_pos_m, double sigma_vel_mps,
               double sigma_bias_mps2) {
  x_ << x_m, y_m, vx_mps, vy_mps, 0.0, 0.0;
  P_.setZero();
  P_(0, 0) = P_(1, 1) = sigma_pos_m * sigma_pos_m;
  P_(2, 2) = P_(3, 3) = sigma_vel_mps * sigma_vel_mps;
  P_(4, 4) = P_(5, 5) = sigma_bias_mps2 * sigma_bias_mps2;
}

void Ekf::predict(double ax_mps2, double ay_mps2, double dt_s, const EkfNoise& q) {
  // p' = v, v' = a_meas - b + w_a, b' = w_b, discretised exactly for a constant input over dt.
  const double dt = dt_s, c = 0.5 * dt * dt;
  const double ux = ax_mps2 - x_(4), uy = ay_mps2 - x_(5);
  x_(0) += x_(2) * dt + c * ux;
  x_(1) += x_(3) * dt + c * uy;
  x_(2) += ux * dt;
  x_(3) += uy * dt;

  // P <- F P F^T with F = [[I, dt I, -c I], [0, I, -dt I], [0, 0, I]] on the 2x2 blocks (p, v, b):
  // F from the left is two row operations, F^T from the right the same on columns.
  // (~70 multiply-adds instead of ~430 for dense 6x6 products; this runs at 250 Hz per agent.)
  P_.topRows<2>() += dt * P_.middleRows<2>(2) - c * P_.bottomRows<2>();
  P_.middleRows<2>(2) -= dt * P_.bottomRows<2>();
  P_.leftCols<2>() += dt * P_.middleCols<2>(2) - c * P_.rightCols<2>();
  P_.middleCols<2>(2) -= dt * P_.rightCols<2>();

  if (cm_.anchors > 0) {
    // cov(x, consider) <- F cov(x, consider): the same row operations as on P; then the fields decay with the
    // distance travelled over the step (the estimated speed): f' = rho f + w changes C by rho, B not at all.
    const double speed_mps = std::hypot(x_(2), x_(3));
    C_.topRows<2>() += dt * C_.middleRows<2>(2) - c * C_.bottomRows<2>();
    C_.middleRows<2>(2) -= dt * C_.bottomRows<2>();
    C_.leftCols(cm_.anchors) *= std::exp(-speed_mps * dt / cm_.field_corr_m);
  }

  // Q: white acceleration of variance sa2 held over dt; bias random walk.
  const double sa2 = q.accel_var_per_step_mps2_2;
  const double qpp = sa2 * c * c, qpv = sa2 * c * dt, qvv = sa2 * dt * dt, qbb = q.bias_walk_var_per_s * dt;
  for (int a = 0; a < 2; ++a) {
    P_(a, a) += qpp;
    P_(a, 2 + a) += qpv;
    P_(2 + a, a) += qpv;
    P_(2 + a, 2 + a) += qvv;
    P_(4 + a, 4 + a) += qbb;
  }
}

UpdateOutcome Ekf::update_position_scalar(double innovation, double hx, double hy, double r_m2, double gate_sigma) {
  Row h = Row::Zero();
  h(0) = hx;
  h(1) = hy;
  return update(innovation, h, r_m2, gate_sigma);
}

UpdateOutcome Ekf::update(double innovation, const Row& H, double r, double gate_sigma) {
  // P H^T summed over the non-zero entries of H in index order (a position row costs two columns).
  Vec pht = Vec::Zero();
  bool first = true;
  for (int c = 0; c < kN; ++c) {
    if (H(c) == 0.0) continue;
    if (first) {
      pht = P_.col(c) * H(c);
      first = false;
    } else {
      pht += P_.col(c) * H(c);
    }
  }
  double s = 0.0;
  for (int c = 0; c < kN; ++c)
    if (H(c) != 0.0) s += H(c) * pht(c);
  s += r;
  if (!(s > 0.0) || !std::isfinite(innovation)) return UpdateOutcome::kRejected;
  if (gate_sigma > 0.0 && innovation * innovation > gate_sigma * gate_sigma * s) return UpdateOutcome::kRejected;
  const Vec k = pht / s;
  x_ += k * innovation;
  // Joseph form P = (I - K H) P (I - K H)^T + K R K^T, evaluated without forming I - K H:
  // B = P - K (H P), then B (I - K H)^T = B - (B H^T) K^T. O(n^2) instead of two dense products.
  Mat b = P_ - k * pht.transpose();  // H P = (P H^T)^T since P is symmetric
  Vec bht = Vec::Zero();
  first = true;
  for (int c = 0; c < kN; ++c) {
    if (H(c) == 0.0) continue;
    if (first) {
      bht = b.col(c) * H(c);
      first = false;
    } else {
      bht += b.col(c) * H(c);
    }
  }
  Mat pn = b - bht * k.transpose() + (k * k.transpose()) * r;
  P_ = 0.5 * (pn + pn.transpose());
  if (cm_.anchors > 0) C_ -= k * (H * C_);  // C <- (I - K H) C (the measurement carries no consider state)
  return UpdateOutcome::kApplied;
}

ConsiderModel ConsiderModel::from(const Params& p, int anchors) {
  ConsiderModel m;
  if ((p.ekf_link_bias_sigma_m <= 0 && p.ekf_anchor_offset_sigma_m <= 0) || anchors <= 0) return m;
  m.anchors = anchors;
  m.field_var_m2 = p.ekf_link_bias_sigma_m * p.ekf_link_bias_sigma_m;
  m.field_corr_m = p.ekf_link_bias_corr_m;
  m.offset_var_m2 = p.ekf_anchor_offset_sigma_m * p.ekf_anchor_offset_sigma_m;
  return m;
}

void Ekf::set_consider(const ConsiderModel& m) {
  cm_ = m.anchors > 0 ? m : ConsiderModel{};
  C_ = ConsiderCov::Zero(kN, 2 * cm_.anchors);
}

void Ekf::consider_terms(int anchor_i, int anchor_j, Vec& u, double& q) const {
  const int n = cm_.anchors;
  u = C_.col(anchor_j) - C_.col(anchor_i) + C_.col(n + anchor_j) - C_.col(n + anchor_i);
  q = anchor_i == anchor_j ? 0.0 : 2.0 * (cm_.field_var_m2 + cm_.offset_var_m2);
}

UpdateOutcome Ekf::update_consider(double innovation, const Row& H, double r, int anchor_i, int anchor_j,
                                   double gate_sigma) {
  const int n = cm_.anchors;
  if (n <= 0 || anchor_i < 0 || anchor_j < 0 || anchor_i >= n || anchor_j >= n) return update(innovation, H, r, gate_sigma);
  Vec u;
  double q;
  consider_terms(anchor_i, anchor_j, u, q);
  const Vec pht = P_ * H.transpose() + u;
  const double s = (H * P_ * H.transpose())(0, 0) + 2.0 * (H * u)(0, 0) + q + r;
  if (!(s > 0.0) || !std::isfinite(innovation)) return UpdateOutcome::kRejected;
  if (gate_sigma > 0.0 && innovation * innovation > gate_sigma * gate_sigma * s) return UpdateOutcome::kRejected;
  const Vec k = pht / s;
  x_ += k * innovation;
  // Joseph form with the consider terms: A P A^T - A u K^T - K u^T A^T + K (q + R) K^T, A = I - K H.
  const Mat a = Mat::Identity() - k * H;
  const Vec au = a * u;
  Mat pn = a * P_ * a.transpose() - au * k.transpose() - k * au.transpose() + (k * k.transpose()) * (q + r);
  P_ = 0.5 * (pn + pn.transpose());
  // C <- A C - K h_b B: h_b B is +var at j, -var at i in each block.
  ConsiderCov cn = a * C_;
  if (anchor_i != anchor_j) {
    cn.col(anchor_j) -= k * cm_.field_var_m2;
    cn.col(anchor_i) += k * cm_.field_var_m2;
    cn.col(n + anchor_j) -= k * cm_.offset_var_m2;
    cn.col(n + anchor_i) += k * cm_.offset_var_m2;
  }
  C_ = cn;
  return UpdateOutcome::kApplied;
}

}  // namespace uwbsim
