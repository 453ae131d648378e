// The LOS TWR range error (SPEC 3.5, issue 20): n = mu + sigma z, plus, with probability w, a late first
// path's excess e ~ Exp(mean b) (a one-sided tail). The thesis's Gaussian is w = 0, mu = 0. Fitted to the
// MILUV drone-to-drone ranges (docs/errors.md): mu -0.048 m, sigma 0.073 m, w 0.23, b 0.25 m.
#pragma once
#include <cmath>

#include "uwbsim/params.h"
#include "uwbsim/rng.h"

namespace uwbsim {

struct TwrNoiseLaw {
  double sigma_m = 0;        // the core's standard deviation
  double core_mean_m = 0;    // the core's mean
  double tail_fraction = 0;  // w: share of ranges with a late first path
  double tail_mean_m = 0;    // b: the mean of that excess

  /// One draw; with w = 0 exactly the normal draw of sigma (the thesis's law, bit for bit).
  double sample_m(Rng& rng) const {
    const double core = rng.normal(sigma_m);
    if (tail_fraction <= 0) return core + core_mean_m;
    const double late = rng.uniform() < tail_fraction ? -tail_mean_m * std::log(1.0 - rng.uniform()) : 0.0;
    return core + core_mean_m + late;
  }
  /// The law's mean and standard deviation (the oracle's and the bound's range noise).
  double mean_m() const { return core_mean_m + tail_fraction * tail_mean_m; }
  double sd_m() const {
    if (tail_fraction <= 0) return sigma_m;
    return std::sqrt(sigma_m * sigma_m + tail_fraction * (2.0 - tail_fraction) * tail_mean_m * tail_mean_m);
  }
};

/// The generator's law of the preferences: sigma_twr_m and the err_twr_* tail (0: the Gaussian).
inline TwrNoiseLaw twr_noise_law(const Params& p) {
  return {p.sigma_twr_m, p.err_twr_core_mean_m, p.err_twr_tail_fraction, p.err_twr_tail_mean_m};
}

}  // namespace uwbsim
