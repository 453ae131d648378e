#include "accelerometer.h"

#include <cmath>

namespace uwbsim {

Accelerometer::Accelerometer(const Scenario& s, uint64_t id)
    : noise_sigma_(s.prefs.accel_noise_sigma_mps2),
      walk_step_sigma_(s.prefs.accel_bias_walk_mps2_sqrt_s * std::sqrt(s.dt_s)),
      noise_(s.prefs.seed, id, Purpose::kAccelNoise) {
  // The bias is drawn first from its stream, the random walk continues the same stream.
  Rng bias(s.prefs.seed, id, Purpose::kAccelBias);
  bias_x_ = bias.normal(s.prefs.accel_bias_sigma_mps2);
  bias_y_ = bias.normal(s.prefs.accel_bias_sigma_mps2);
  walk_ = bias;
  if (s.prefs.err_attitude_sigma_deg > 0) {
    // Stationary Gauss-Markov: e' = phi e + w, phi = exp(-dt / tau), var(w) = sigma^2 (1 - phi^2); starts stationary.
    att_sigma_rad_ = s.prefs.err_attitude_sigma_deg * M_PI / 180.0;
    att_phi_ = std::exp(-s.dt_s / s.prefs.err_attitude_tau_s);
    att_step_sigma_rad_ = att_sigma_rad_ * std::sqrt(1.0 - att_phi_ * att_phi_);
    g_mps2_ = s.prefs.gravity_mps2;
    att_ = Rng(s.prefs.seed, id, Purpose::kErrAttitude);
    att_x_rad_ = att_.normal(att_sigma_rad_);
    att_y_rad_ = att_.normal(att_sigma_rad_);
  }
}

AccelReading Accelerometer::take_mean() {
  AccelReading r;
  if (n_ > 0) {
    // The white noise of the n samples enters the filter only through their sum, which is exactly
    // N(0, n sigma^2): one draw per axis per reading instead of one per sample (same statistics).
    if (n_ != sqrt_n_for_) {  // n is the same at every EKF step but the first: one sqrt per run
      sigma_sum_ = noise_sigma_ * std::sqrt(static_cast<double>(n_));
      sqrt_n_for_ = n_;
    }
    const double s = sigma_sum_;
    const double nx = noise_.normal(s), ny = noise_.normal(s);
    r = {(sum_x_ + nx) / n_, (sum_y_ + ny) / n_, n_};
  }
  sum_x_ = sum_y_ = 0;
  n_ = 0;
  return r;
}

}  // namespace uwbsim
