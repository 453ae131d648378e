// Per-agent EKF (SPEC 4): state [px, py, vx, vy, bx, by] (position, velocity,
// accelerometer bias), accelerometer as the prediction input, scalar updates in
// Joseph form. Measurement models live one per file (mm_tdoa.cpp, mm_twr.cpp).
#pragma once
#include <Eigen/Core>

namespace uwbsim {

struct Params;

/// Noise model of the prediction step, derived from the preferences once.
struct EkfNoise {
  double accel_var_per_step_mps2_2;  // variance of the mean accelerometer reading over one EKF step
  double bias_walk_var_per_s;        // bias random-walk density squared
  static EkfNoise from(const Params& p);
};

/// Schmidt "consider" states of the TDOA errors that persist (issue 20, docs/errors.md, "The link field's
/// persistence, told"): per static anchor j a link-bias field f_j (a Gauss-Markov process in the distance
/// travelled, correlation exp(-s / corr)) and a clock offset o_j (constant); a TDOA pair (i, j) carries
/// f_j - f_i + o_j - o_i. The filter keeps their cross-covariance C with its state and accounts for it in
/// every update, but never estimates them (their covariance stays the prior's: B = diag(field, offset)).
struct ConsiderModel {
  int anchors = 0;               // 0 = off: no consider states, every operation as without them
  double field_var_m2 = 0;       // sigma_f^2 of one link's field
  double field_corr_m = 1;       // its exponential correlation length in distance travelled
  double offset_var_m2 = 0;      // sigma_o^2 of one anchor's offset
  /// What the preferences tell (ekf_link_bias_sigma_m, ekf_link_bias_corr_m, ekf_anchor_offset_sigma_m) for
  /// `anchors` static anchors: off unless one of the two spreads is set.
  static ConsiderModel from(const Params& p, int anchors);
};

/// Outcome of one scalar update.
enum class UpdateOutcome { kApplied, kRejected };

class Ekf {
 public:
  static constexpr int kN = 6;
  using Vec = Eigen::Matrix<double, kN, 1>;
  using Mat = Eigen::Matrix<double, kN, kN>;
  using Row = Eigen::Matrix<double, 1, kN>;

  // Sized at run time (2 columns per anchor, none when off): an agent without consider states carries no storage.
  using ConsiderCov = Eigen::Matrix<double, kN, Eigen::Dynamic>;

  /// Starts at position/velocity (x, y, vx, vy) with zero bias and diagonal covariance.
  void init(double x_m, double y_m, double vx_mps, double vy_mps, double sigma_pos_m, double sigma_vel_mps,
            double sigma_bias_mps2);
  /// Propagates by dt with the mean accelerometer reading (ax, ay) over the step.
  void predict(double ax_mps2, double ay_mps2, double dt_s, const EkfNoise& q);
  /// Scalar update z = h(x) + v, v ~ N(0, r): `innovation` = z - h(x), `h_pos` = dh/d(px, py).
  /// Rejected (state untouched) when gate_sigma > 0 and innovation^2 > gate^2 * S.
  UpdateOutcome update_position_scalar(double innovation, double hx, double hy, double r_m2, double gate_sigma);
  /// Turns on the consider states of `m`, uncorrelated with the state; anchors = 0: off.
  void set_consider(const ConsiderModel& m);
  bool considers() const { return cm_.anchors > 0; }
  const ConsiderModel& consider_model() const { return cm_; }
  const ConsiderCov& consider_cov() const { return C_; }
  /// For a TDOA pair (i, j) with the consider states on: u = C h_b^T and q = h_b B h_b^T, h_b the pair's row
  /// over the consider states (+1 at j, -1 at i, field and offset), so S = H P H^T + 2 H u + q + R.
  void consider_terms(int anchor_i, int anchor_j, Vec& u, double& q) const;
  /// The Schmidt update of a TDOA pair (i, j) (consider states on): x and P with the gain (P H^T + u) / S, C
  /// with (I - K H) C - K h_b B; B unchanged. Gated like update() on the first innovation.
  UpdateOutcome update_consider(double innovation, const Row& H, double r, int anchor_i, int anchor_j, double gate_sigma);
  /// The shared scalar update for any row H (a measurement model's output): Joseph form, gated like the above.
  /// Zero entries of H cost nothing, so a position-only row gives the very same bits as update_position_scalar.
  UpdateOutcome update(double innovation, const Row& H, double r, double gate_sigma);

  double px() const { return x_(0); }
  double py() const { return x_(1); }
  double vx() const { return x_(2); }
  double vy() const { return x_(3); }
  double bx() const { return x_(4); }
  double by() const { return x_(5); }
  double pxx() const { return P_(0, 0); }
  double pxy() const { return P_(0, 1); }
  double pyy() const { return P_(1, 1); }
  const Vec& x() const { return x_; }
  const Mat& P() const { return P_; }
  /// P_xx and P_yy grow by beta (m^2): independent position uncertainty added, as a process noise would (the
  /// consider cross-covariance is unchanged). The TDOA recovery rule's widening (mm_tdoa_update).
  void widen_position(double beta_m2) {
    P_(0, 0) += beta_m2;
    P_(1, 1) += beta_m2;
  }
  /// P <- factor P (factor >= 1): the covariance intersection's P / omega (scheme ci, mm_twr_ci). The consider
  /// cross-covariance C is kept: [P, C; C^T, B] stays positive semi-definite when P only grows.
  void inflate_covariance(double factor) { P_ *= factor; }
  /// Sets state and covariance: the view of an agent's block of the centralised filter (scheme central).
  void set(const Vec& x, const Mat& P) {
    x_ = x;
    P_ = P;
  }

 private:
  Vec x_ = Vec::Zero();
  Mat P_ = Mat::Identity();
  ConsiderModel cm_;
  ConsiderCov C_;  // cov(state, consider states): field columns 0..anchors-1, then the offsets
};

}  // namespace uwbsim
