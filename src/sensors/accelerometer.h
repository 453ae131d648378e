// Accelerometer (SPEC 3.4): true horizontal acceleration + white Gaussian noise
// per axis per sample + a per-agent bias (constant, drawn once from
// N(0, sigma_b^2), with an optional random walk). The EKF is not told the bias.
// Samples at the tick rate are averaged over each EKF step: that mean is the
// reading the filter's prediction gets. Its white-noise part is drawn once per
// reading as the sum's exact law N(0, n sigma^2) (the filter never sees a
// single sample), which saves 2(n-1) normal draws per agent and EKF step.
#pragma once
#include <cmath>
#include <cstdint>

#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"

namespace uwbsim {

struct AccelReading {
  double ax_mps2 = 0, ay_mps2 = 0;  // mean over the samples since the last reading
  int samples = 0;
};

class Accelerometer {
 public:
  Accelerometer() = default;
  /// Agent `id`'s sensor: its bias and noise streams come from (seed, id).
  Accelerometer(const Scenario& s, uint64_t id);
  /// One sample at the tick rate of the true acceleration (inline: it runs every tick).
  void sample(double true_ax_mps2, double true_ay_mps2) {
    if (walk_step_sigma_ > 0) {
      bias_x_ += walk_.normal(walk_step_sigma_);
      bias_y_ += walk_.normal(walk_step_sigma_);
    }
    if (att_sigma_rad_ > 0) {
      // Issue 20: the attitude estimate's error (Gauss-Markov, per axis) leaks g tan(e) into the
      // horizontal acceleration the filter is given.
      att_x_rad_ = att_phi_ * att_x_rad_ + att_.normal(att_step_sigma_rad_);
      att_y_rad_ = att_phi_ * att_y_rad_ + att_.normal(att_step_sigma_rad_);
      sum_x_ += g_mps2_ * std::tan(att_x_rad_);
      sum_y_ += g_mps2_ * std::tan(att_y_rad_);
    }
    sum_x_ += true_ax_mps2 + bias_x_;
    sum_y_ += true_ay_mps2 + bias_y_;
    ++n_;
  }
  /// The mean of the samples since the last call, and starts a new mean.
  AccelReading take_mean();
  double bias_x_mps2() const { return bias_x_; }
  double bias_y_mps2() const { return bias_y_; }

 private:
  double noise_sigma_ = 0, walk_step_sigma_ = 0;  // per sample
  double bias_x_ = 0, bias_y_ = 0;
  double sum_x_ = 0, sum_y_ = 0;
  int n_ = 0;
  int sqrt_n_for_ = 0;     // the n that sigma_sum_ was computed for
  double sigma_sum_ = 0;   // noise_sigma_ * sqrt(n): the sigma of the sum of n samples' noise
  Rng noise_, walk_;
  // Attitude error (issue 20): off when att_sigma_rad_ = 0 (its stream is then never drawn from).
  double att_sigma_rad_ = 0, att_phi_ = 0, att_step_sigma_rad_ = 0, g_mps2_ = 0;
  double att_x_rad_ = 0, att_y_rad_ = 0;
  Rng att_;
};

}  // namespace uwbsim
