#include "errors/persistent_errors.h"

#include <cmath>

#include "uwbsim/rng.h"

namespace uwbsim::errors {

double LinkField::at(double x_m, double y_m) const {
  if (amplitude == 0) return 0.0;
  double s = 0;
  for (int k = 0; k < kFeatures; ++k) s += std::cos(wx[static_cast<size_t>(k)] * x_m + wy[static_cast<size_t>(k)] * y_m +
                                                    phase[static_cast<size_t>(k)]);
  return amplitude * s;
}

LinkField draw_link_field(const Params& p, uint64_t agent, int anchor) {
  LinkField f;
  if (p.err_link_bias_sigma_m <= 0) return f;
  // exp(-(h/L)^2) = exp(-h^2 / (2 l^2)) with l = L / sqrt(2): frequencies ~ N(0, 1/l^2) = N(0, 2/L^2).
  Rng r(p.seed, hash3(agent, static_cast<uint64_t>(anchor), 0x4c494e4bULL), Purpose::kErrLinkBias);
  const double w_sigma = std::sqrt(2.0) / p.err_link_bias_corr_m;
  for (int k = 0; k < LinkField::kFeatures; ++k) {
    f.wx[static_cast<size_t>(k)] = r.normal(w_sigma);
    f.wy[static_cast<size_t>(k)] = r.normal(w_sigma);
    f.phase[static_cast<size_t>(k)] = 2.0 * M_PI * r.uniform();
  }
  f.amplitude = p.err_link_bias_sigma_m * std::sqrt(2.0 / LinkField::kFeatures);
  return f;
}

bool ErrorModel::any(const Params& p) {
  return p.err_anchor_survey_sigma_m > 0 || p.err_tdoa_anchor_offset_sigma_m > 0 || p.err_link_bias_sigma_m > 0 ||
         p.err_tdoa_sep_bias_m != 0 || p.err_tdoa_sep_bias_per_m != 0 || p.err_twr_delay_mean_m != 0 || p.err_twr_delay_sigma_m > 0 ||
         (p.err_twr_calibrated && p.err_twr_delay_residual_m > 0);
}

ErrorModel::ErrorModel(const Params& p)
    : n_anchors_(p.anchors.size()), link_sigma_m_(p.err_link_bias_sigma_m) {
  const size_t n = p.anchors.size();
  pair_bias_m_.assign(n * n, 0.0);
  if (p.err_tdoa_sep_bias_m != 0 || p.err_tdoa_sep_bias_per_m != 0)
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) {
        const double sep = std::hypot(p.anchors[j].x_m - p.anchors[i].x_m, p.anchors[j].y_m - p.anchors[i].y_m);
        const double c = std::clamp(sep, p.err_tdoa_sep_min_m, std::max(p.err_tdoa_sep_min_m, p.err_tdoa_sep_max_m));
        pair_bias_m_[i * n + j] = p.err_tdoa_sep_bias_m + p.err_tdoa_sep_bias_per_m * c;
      }
  true_anchor_ = p.anchors;
  offset_m_.assign(n, 0.0);
  for (size_t j = 0; j < n; ++j) {
    if (p.err_anchor_survey_sigma_m > 0) {
      Rng r(p.seed, j, Purpose::kErrSurvey);
      true_anchor_[j].x_m += r.normal(p.err_anchor_survey_sigma_m);
      true_anchor_[j].y_m += r.normal(p.err_anchor_survey_sigma_m);
    }
    if (p.err_tdoa_anchor_offset_sigma_m > 0) {
      Rng r(p.seed, j, Purpose::kErrAnchorOffset);
      offset_m_[j] = r.normal(p.err_tdoa_anchor_offset_sigma_m);
    }
  }
  // Antenna delay of each radio: half of a pair's range bias is each end's. Calibrated: the mean and
  // the spread are measured and removed, a residual per radio stays.
  delay_m_.assign(static_cast<size_t>(p.agents), 0.0);
  for (int a = 0; a < p.agents; ++a) {
    Rng r(p.seed, static_cast<uint64_t>(a), Purpose::kErrTwrDelay);
    const double z = r.normal();
    delay_m_[static_cast<size_t>(a)] =
        p.err_twr_calibrated ? p.err_twr_delay_residual_m * z : 0.5 * p.err_twr_delay_mean_m + p.err_twr_delay_sigma_m * z;
  }
}

double ErrorModel::twr_bias_m(int a, int b) const { return delay_m_[static_cast<size_t>(a)] + delay_m_[static_cast<size_t>(b)]; }

double tdoa_persistent_m(const ErrorModel& e, const std::vector<LinkField>& fields, int i, int j, double x_m, double y_m) {
  double b = e.anchor_offset_m(j) - e.anchor_offset_m(i) + e.pair_bias_m(i, j);
  if (e.link_fields())
    b += fields[static_cast<size_t>(j)].at(x_m, y_m) - fields[static_cast<size_t>(i)].at(x_m, y_m);
  return b;
}

}  // namespace uwbsim::errors
