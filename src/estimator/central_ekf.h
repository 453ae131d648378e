// Centralised EKF (SPEC 5.1): one filter over the stacked states of all agents,
// block k = [px, py, vx, vy, bx, by] of agent k (the single-agent Ekf's state).
// It is the ideal the decentralised schemes of SPEC 5 approximate: every TWR range
// is one scalar update whose Jacobian touches both agents' blocks, so the
// cross-covariances it creates are kept exactly.
//
// Cost (n agents, m = 6n): a prediction of agent i touches only the rows and columns
// of block i (F is block diagonal and the same for every agent), O(m) per agent,
// O(m^2) for the swarm; an update is a rank-two Joseph step, O(m^2). No dense
// m x m products anywhere.
//
// Equivalence: with n = 1 the prediction and the update are the single-agent Ekf's
// equations, so the numbers agree to rounding (tests/estimator/test_central_ekf.cpp).
#pragma once
#include <Eigen/Core>
#include <utility>
#include <vector>

#include "uwbsim/ekf.h"
#include "uwbsim/measurement.h"

namespace uwbsim {

/// One scalar measurement row over the joint state, stored sparsely: (index, dh/dx) in increasing index order.
struct JointRow {
  std::vector<std::pair<int, double>> entries;
  void clear() { entries.clear(); }
  void add(int index, double value) { entries.emplace_back(index, value); }
  /// Places an agent-state row H (a measurement model's output) in block `agent`; zero entries are skipped.
  void add_block(int agent, const Ekf::Row& H, double sign = 1.0);
};

/// The joint covariance and its two operations, shared by the centralised filter and the PCRB.
/// P is stored as its lower triangle (exactly symmetric by construction). Cost: an agent's prediction
/// updates its own 6x6 block at once (what the metrics read) and defers its cross-covariance rows and
/// columns; the first full use applies the deferred F_i(sum of dt) to them in one O(m) pass per agent
/// (F composes: F(a) F(b) = F(a + b), and Q is block diagonal, so nothing else is pending). An update
/// is one symmetric rank-two step, O(m^2).
class JointCovariance {
 public:
  static constexpr int kB = Ekf::kN;  // states per agent

  explicit JointCovariance(int agents);
  int agents() const { return n_; }
  /// Agent i's block set to diag(sp^2, sp^2, sv^2, sv^2, sb^2, sb^2), its cross-covariances to zero.
  void init_agent(int i, double sigma_pos_m, double sigma_vel_mps, double sigma_bias_mps2);
  /// P <- F_i P F_i^T + Q_i for agent i's step of dt (F_i: agent i's block of F, identity elsewhere).
  void predict(int i, double dt_s, const EkfNoise& q);
  /// P H^T, S = H P H^T + r and K = P H^T / S for a row; false when S is not positive.
  bool innovation_covariance(const JointRow& H, double r, double& s);
  /// Joseph-form update with the gain of the last innovation_covariance call.
  void joseph_update(double s);
  /// The gain of the last innovation_covariance call, K = P H^T / s.
  const Eigen::VectorXd& gain() const { return k_; }

  /// The whole joint covariance (applies the deferred propagation first).
  const Eigen::MatrixXd& P() const;
  double pxx(int i) const { return P_(kB * i, kB * i); }
  double pxy(int i) const { return P_(kB * i + 1, kB * i); }  // the lower triangle is the stored one
  double pyy(int i) const { return P_(kB * i + 1, kB * i + 1); }
  /// Any entry P(r, c) (applies the deferred propagation first).
  double entry(int r, int c) const {
    flush();
    return r >= c ? P_(r, c) : P_(c, r);
  }
  /// Agent i's 6x6 diagonal block (always current: predictions update it at once).
  Ekf::Mat block(int i) const { return P_.block<kB, kB>(kB * i, kB * i).selfadjointView<Eigen::Lower>(); }

 private:
  void flush() const;
  int n_;
  mutable Eigen::MatrixXd P_;
  mutable std::vector<double> pending_dt_s_;  // per agent: time its cross-covariances still have to be propagated
  mutable bool pending_ = false;
  // Workspace reused by every update (no allocation per update).
  Eigen::VectorXd pht_, k_, v_;
};

class CentralEkf {
 public:
  static constexpr int kB = JointCovariance::kB;

  explicit CentralEkf(int agents);
  int agents() const { return cov_.agents(); }
  /// Iterated updates (preference joint_iterations): each TDOA and TWR update relinearises its model up to
  /// `k` times about the updated estimate (the iterated EKF: Gauss-Newton on the update's MAP problem,
  /// Bell and Cathey 1993); k = 1 is the EKF, bit for bit. The gate tests the first linearisation.
  void set_iterations(int k) { iterations_ = k < 1 ? 1 : k; }
  int iterations() const { return iterations_; }
  /// Second-order updates (preference joint_second_order): the TDOA and TWR models' curvature over the
  /// position covariance enters the update as the Gaussian second-order filter's terms (Gelb 1974, 6.1):
  /// h += tr(M P) / 2 and r += tr(M P M P) / 2, M = the model's Hessian over the positions. Off: the EKF.
  void set_second_order(bool on) { second_order_ = on; }
  /// Relinearisations the iterated updates ran, in all (0 with k = 1).
  int64_t relinearisations() const { return relinearisations_; }

  /// Agent i starts at (x, y, vx, vy) with zero bias, uncorrelated with the others (as Ekf::init).
  void init_agent(int i, double x_m, double y_m, double vx_mps, double vy_mps, double sigma_pos_m,
                  double sigma_vel_mps, double sigma_bias_mps2);
  /// Propagates agent i's block by dt with its mean accelerometer reading (Ekf::predict's equations).
  void predict(int i, double ax_mps2, double ay_mps2, double dt_s, const EkfNoise& q);
  /// Scalar update of any joint row: innovation = z - h(x). Gated like Ekf::update.
  UpdateOutcome update(double innovation, const JointRow& H, double r, double gate_sigma);
  /// A measurement model's row (mm_tdoa, mm_twr with a fixed anchor) placed in agent i's block.
  UpdateOutcome update_agent(int i, const ScalarMeasurement& m, double gate_sigma);
  /// TDOA of agent i (SPEC 4): mm_tdoa on agent i's block.
  UpdateOutcome update_tdoa(int i, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m, double d_m,
                            double sigma_m, double gate_sigma);
  /// TWR between agents i and j (SPEC 5.1): z = |p_i - p_j| + n, n ~ N(0, r), one scalar update with
  /// H_i = u^T, H_j = -u^T, u = (p_i - p_j)/|p_i - p_j| at the joint estimate. Rejected when i == j or
  /// the two estimates coincide.
  UpdateOutcome update_range(int i, int j, double z_m, double r_m2, double gate_sigma);
  /// The 2.5-D-free TDOA and TWR models' row and z - h at the joint state xl (false where undefined).
  static bool tdoa_row(const Eigen::VectorXd& xl, int i, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m,
                       double d_m, JointRow& row, double& innovation);
  static bool range_row(const Eigen::VectorXd& xl, int i, int j, double z_m, JointRow& row, double& innovation);

  /// Agent i's block of the state, [px, py, vx, vy, bx, by].
  Ekf::Vec block(int i) const { return x_.segment<kB>(kB * i); }
  /// Agent i's 6x6 block of the covariance (its own filter's view).
  Ekf::Mat block_cov(int i) const { return cov_.block(i); }
  double px(int i) const { return x_(kB * i); }
  double py(int i) const { return x_(kB * i + 1); }
  double pxx(int i) const { return cov_.pxx(i); }
  double pxy(int i) const { return cov_.pxy(i); }
  double pyy(int i) const { return cov_.pyy(i); }
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::MatrixXd& P() const { return cov_.P(); }

 private:
  // The iterated update of a model given as row(xl, row, innovation); r its variance.
  template <typename Model>
  UpdateOutcome update_iterated(const Model& model, double r, double gate_sigma);

  Eigen::VectorXd x_;
  JointCovariance cov_;
  JointRow row_;  // reused by the model updates
  int iterations_ = 1;
  bool second_order_ = false;
  int64_t relinearisations_ = 0;
  Eigen::VectorXd xl_;  // the iterated update's linearisation point
};

}  // namespace uwbsim
