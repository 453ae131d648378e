// Centralised EKF (SPEC 5.1). The prediction and the update are the single-agent Ekf's
// (src/estimator/ekf.cpp) on agent i's rows and columns of the joint matrices.
#include "central_ekf.h"

#include <algorithm>
#include <cmath>

#include "uwbsim/geometry.h"

namespace uwbsim {

void JointRow::add_block(int agent, const Ekf::Row& H, double sign) {
  for (int c = 0; c < Ekf::kN; ++c)
    if (H(c) != 0.0) add(Ekf::kN * agent + c, sign * H(c));
}

JointCovariance::JointCovariance(int agents)
    : n_(agents),
      P_(Eigen::MatrixXd::Zero(kB * agents, kB * agents)),
      pending_dt_s_(static_cast<size_t>(agents), 0.0),
      pht_(kB * agents),
      k_(kB * agents),
      v_(kB * agents) {}

void JointCovariance::init_agent(int i, double sigma_pos_m, double sigma_vel_mps, double sigma_bias_mps2) {
  flush();
  const int o = kB * i;
  P_.middleRows(o, kB).setZero();
  P_.middleCols(o, kB).setZero();
  P_(o, o) = P_(o + 1, o + 1) = sigma_pos_m * sigma_pos_m;
  P_(o + 2, o + 2) = P_(o + 3, o + 3) = sigma_vel_mps * sigma_vel_mps;
  P_(o + 4, o + 4) = P_(o + 5, o + 5) = sigma_bias_mps2 * sigma_bias_mps2;
}

// Storage: only the lower triangle of P_ (diagonal included) is maintained; P() mirrors it on demand.
// Every operation below reads and writes the lower triangle, which halves the cost of an update.

void JointCovariance::predict(int i, double dt_s, const EkfNoise& q) {
  // F = diag(F_1..F_n), F_k = [[I, dt I, -c I], [0, I, -dt I], [0, 0, I]] on the 2x2 blocks (p, v, b)
  // (SPEC 4, Ekf::predict). Agent i's own block: F_i P_ii F_i^T + Q_i now, with Ekf::predict's row and
  // column operations, then symmetrised. Its cross-covariances P_ij only ever get F_i from one side
  // (Q is block diagonal), so they wait in pending_dt_s_ until the next full use.
  const int o = kB * i;
  const double dt = dt_s, c = 0.5 * dt * dt;
  Ekf::Mat B = P_.block<kB, kB>(o, o).selfadjointView<Eigen::Lower>();
  B.topRows<2>() += dt * B.middleRows<2>(2) - c * B.bottomRows<2>();
  B.middleRows<2>(2) -= dt * B.bottomRows<2>();
  B.leftCols<2>() += dt * B.middleCols<2>(2) - c * B.rightCols<2>();
  B.middleCols<2>(2) -= dt * B.rightCols<2>();
  // Q: white acceleration of variance sa2 held over dt; bias random walk (Ekf::predict).
  const double sa2 = q.accel_var_per_step_mps2_2;
  const double qpp = sa2 * c * c, qpv = sa2 * c * dt, qvv = sa2 * dt * dt, qbb = q.bias_walk_var_per_s * dt;
  for (int a = 0; a < 2; ++a) {
    B(a, a) += qpp;
    B(a, 2 + a) += qpv;
    B(2 + a, a) += qpv;
    B(2 + a, 2 + a) += qvv;
    B(4 + a, 4 + a) += qbb;
  }
  P_.block<kB, kB>(o, o) = 0.5 * (B + B.transpose());
  if (n_ > 1) {
    pending_dt_s_[static_cast<size_t>(i)] += dt_s;
    pending_ = true;
  }
}

void JointCovariance::flush() const {
  if (!pending_) return;
  // Agent i's deferred time D: F_i(D) = F_i(dt)^m since F(a) F(b) = F(a + b). In the lower triangle,
  // block row i left of the diagonal holds P_ij (j < i): F_i from the left, two row operations;
  // block column i below the diagonal holds P_ji (j > i): F_i^T from the right, two column operations.
  // Each P_ij thus ends as F_i P_ij F_j^T once both agents are flushed.
  const Eigen::Index m = P_.rows();
  for (int i = 0; i < n_; ++i) {
    double& d = pending_dt_s_[static_cast<size_t>(i)];
    if (d == 0.0) continue;
    const int o = kB * i;
    const double c = 0.5 * d * d;
    if (o > 0) {
      auto R = P_.block(o, 0, kB, o);
      R.topRows<2>() += d * R.middleRows<2>(2) - c * R.bottomRows<2>();
      R.middleRows<2>(2) -= d * R.bottomRows<2>();
    }
    if (o + kB < m) {
      auto C = P_.block(o + kB, o, m - o - kB, kB);
      C.leftCols<2>() += d * C.middleCols<2>(2) - c * C.rightCols<2>();
      C.middleCols<2>(2) -= d * C.rightCols<2>();
    }
    d = 0.0;
  }
  pending_ = false;
}

const Eigen::MatrixXd& JointCovariance::P() const {
  flush();
  P_.triangularView<Eigen::StrictlyUpper>() = P_.transpose();
  return P_;
}

bool JointCovariance::innovation_covariance(const JointRow& H, double r, double& s) {
  flush();
  // P H^T over the non-zero entries of H in index order (as Ekf::update), S = H P H^T + r. Column c of
  // the symmetric P is row c left of the diagonal and column c from the diagonal down.
  const Eigen::Index m = P_.rows();
  pht_.setZero();
  for (const auto& [c, h] : H.entries) {
    pht_.head(c) += P_.row(c).head(c).transpose() * h;
    pht_.tail(m - c) += P_.col(c).tail(m - c) * h;
  }
  s = 0.0;
  for (const auto& [c, h] : H.entries) s += h * pht_(c);
  s += r;
  if (!(s > 0.0)) return false;
  k_ = pht_ / s;
  return true;
}

void JointCovariance::joseph_update(double s) {
  // Joseph form, expanded exactly for any gain K (P symmetric, u = P H^T, s = H P H^T + r):
  //   (I - K H) P (I - K H)^T + K r K^T = P - K u^T - u K^T + s K K^T = P - K v^T - v K^T,  v = u - (s/2) K.
  // An error dK in the gain still enters only as s dK dK^T (the reason for the Joseph form), and the
  // update is one symmetric rank-two pass over the lower triangle, O(m^2).
  v_ = pht_ - (0.5 * s) * k_;
  P_.selfadjointView<Eigen::Lower>().rankUpdate(k_, v_, -1.0);
}

CentralEkf::CentralEkf(int agents) : x_(Eigen::VectorXd::Zero(kB * agents)), cov_(agents) {}

void CentralEkf::init_agent(int i, double x_m, double y_m, double vx_mps, double vy_mps, double sigma_pos_m,
                            double sigma_vel_mps, double sigma_bias_mps2) {
  x_.segment<kB>(kB * i) << x_m, y_m, vx_mps, vy_mps, 0.0, 0.0;
  cov_.init_agent(i, sigma_pos_m, sigma_vel_mps, sigma_bias_mps2);
}

void CentralEkf::predict(int i, double ax_mps2, double ay_mps2, double dt_s, const EkfNoise& q) {
  // p' = v, v' = a_meas - b + w_a, b' = w_b, exact for a constant input over dt (Ekf::predict).
  auto xi = x_.segment<kB>(kB * i);
  const double dt = dt_s, c = 0.5 * dt * dt;
  const double ux = ax_mps2 - xi(4), uy = ay_mps2 - xi(5);
  xi(0) += xi(2) * dt + c * ux;
  xi(1) += xi(3) * dt + c * uy;
  xi(2) += ux * dt;
  xi(3) += uy * dt;
  cov_.predict(i, dt_s, q);
}

UpdateOutcome CentralEkf::update(double innovation, const JointRow& H, double r, double gate_sigma) {
  double s = 0.0;
  if (!cov_.innovation_covariance(H, r, s) || !std::isfinite(innovation)) return UpdateOutcome::kRejected;
  if (gate_sigma > 0.0 && innovation * innovation > gate_sigma * gate_sigma * s) return UpdateOutcome::kRejected;
  x_ += cov_.gain() * innovation;
  cov_.joseph_update(s);
  return UpdateOutcome::kApplied;
}

UpdateOutcome CentralEkf::update_agent(int i, const ScalarMeasurement& m, double gate_sigma) {
  row_.clear();
  row_.add_block(i, m.H);
  return update(m.innovation, row_, m.r, gate_sigma);
}

bool CentralEkf::tdoa_row(const Eigen::VectorXd& xl, int i, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m,
                          double d_m, JointRow& row, double& innovation) {
  const auto m = mm_tdoa(xl.segment<kB>(kB * i), ai_x_m, ai_y_m, aj_x_m, aj_y_m, d_m, 1.0);
  if (!m) return false;
  row.clear();
  row.add_block(i, m->H);
  innovation = m->innovation;
  return true;
}

bool CentralEkf::range_row(const Eigen::VectorXd& xl, int i, int j, double z_m, JointRow& row, double& innovation) {
  if (i == j) return false;
  const auto m = mm_twr(xl.segment<kB>(kB * i), xl(kB * j), xl(kB * j + 1), z_m, 1.0);
  if (!m) return false;
  row.clear();
  if (i < j) {
    row.add_block(i, m->H);
    row.add_block(j, m->H, -1.0);
  } else {
    row.add_block(j, m->H, -1.0);
    row.add_block(i, m->H);
  }
  innovation = m->innovation;
  return true;
}

template <typename Model>
UpdateOutcome CentralEkf::update_iterated(const Model& model, double r, double gate_sigma) {
  // Iterated EKF: x_{k+1} = x + K_k (z - h(x_k) - H_k (x - x_k)), K_k = P H_k^T / (H_k P H_k^T + r), from
  // x_0 = x, until the linearisation point stops moving (1e-9 m) or `iterations_` linearisations; then
  // the Joseph update with the last H_k. Only P H_k^T is recomputed per iteration (O(m) for a sparse
  // row); the O(m^2) covariance update runs once.
  double inn = 0, s = 0;
  xl_ = x_;
  if (!model(xl_, row_, inn)) return UpdateOutcome::kRejected;
  if (!cov_.innovation_covariance(row_, r, s) || !std::isfinite(inn)) return UpdateOutcome::kRejected;
  if (gate_sigma > 0.0 && inn * inn > gate_sigma * gate_sigma * s) return UpdateOutcome::kRejected;
  double nu = inn;  // at x_0 = x
  for (int k = 1; k < iterations_; ++k) {
    const Eigen::VectorXd next = x_ + cov_.gain() * nu;
    double moved = 0;
    for (const auto& [c, h] : row_.entries) moved = std::max(moved, std::abs(next(c) - xl_(c)));
    if (!(moved > 1e-9)) break;
    double inn_k = 0, s_k = 0;
    JointRow row_k;
    if (!model(next, row_k, inn_k) || !cov_.innovation_covariance(row_k, r, s_k)) {
      cov_.innovation_covariance(row_, r, s);  // keep the last good linearisation
      break;
    }
    ++relinearisations_;
    xl_ = next;
    row_ = row_k;
    s = s_k;
    nu = inn_k;
    for (const auto& [c, h] : row_.entries) nu -= h * (x_(c) - xl_(c));
  }
  x_ += cov_.gain() * nu;
  cov_.joseph_update(s);
  return UpdateOutcome::kApplied;
}

UpdateOutcome CentralEkf::update_tdoa(int i, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m, double d_m,
                                      double sigma_m, double gate_sigma) {
  if (iterations_ > 1)
    return update_iterated(
        [&](const Eigen::VectorXd& xl, JointRow& row, double& inn) {
          return tdoa_row(xl, i, ai_x_m, ai_y_m, aj_x_m, aj_y_m, d_m, row, inn);
        },
        sigma_m * sigma_m, gate_sigma);
  auto m = mm_tdoa(block(i), ai_x_m, ai_y_m, aj_x_m, aj_y_m, d_m, sigma_m);
  if (m && second_order_) {
    // M = (I - u_j u_j^T) / r_j - (I - u_i u_i^T) / r_i over (x, y); P = agent i's position block.
    const Eigen::Vector2d p(px(i), py(i)), dj = p - Eigen::Vector2d(aj_x_m, aj_y_m), di = p - Eigen::Vector2d(ai_x_m, ai_y_m);
    const double rj = dj.norm(), ri = di.norm();
    const Eigen::Matrix2d M = (Eigen::Matrix2d::Identity() - dj * dj.transpose() / (rj * rj)) / rj -
                              (Eigen::Matrix2d::Identity() - di * di.transpose() / (ri * ri)) / ri;
    Eigen::Matrix2d P;
    P << pxx(i), pxy(i), pxy(i), pyy(i);
    const Eigen::Matrix2d MP = M * P;
    m->innovation -= 0.5 * MP.trace();
    m->r += 0.5 * (MP * MP).trace();
  }
  return m ? update_agent(i, *m, gate_sigma) : UpdateOutcome::kRejected;
}

UpdateOutcome CentralEkf::update_range(int i, int j, double z_m, double r_m2, double gate_sigma) {
  if (i == j) return UpdateOutcome::kRejected;
  if (iterations_ > 1)
    return update_iterated(
        [&](const Eigen::VectorXd& xl, JointRow& row, double& inn) { return range_row(xl, i, j, z_m, row, inn); }, r_m2,
        gate_sigma);
  // mm_twr with agent j's estimate as the anchor gives z - |p_i - p_j| and H_i = u^T; H_j = -u^T.
  auto m = mm_twr(block(i), px(j), py(j), z_m, r_m2);
  if (!m) return UpdateOutcome::kRejected;
  if (second_order_) {
    // M = u_perp u_perp^T / d over p_i - p_j, whose covariance is P_ii + P_jj - P_ij - P_ji.
    const int a = kB * i, b = kB * j;
    Eigen::Matrix2d P;
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c)
        P(r, c) = cov_.entry(a + r, a + c) + cov_.entry(b + r, b + c) - cov_.entry(a + r, b + c) - cov_.entry(b + r, a + c);
    const double d = distance_m(px(i) - px(j), py(i) - py(j));
    const Eigen::Vector2d up(-m->H(1), m->H(0));  // H = u^T
    const double s_perp = up.dot(P * up);
    m->innovation -= 0.5 * s_perp / d;
    m->r += 0.5 * s_perp * s_perp / (d * d);
  }
  row_.clear();
  // Entries in increasing index order, as the update sums them.
  if (i < j) {
    row_.add_block(i, m->H);
    row_.add_block(j, m->H, -1.0);
  } else {
    row_.add_block(j, m->H, -1.0);
    row_.add_block(i, m->H);
  }
  return update(m->innovation, row_, m->r, gate_sigma);
}

}  // namespace uwbsim
