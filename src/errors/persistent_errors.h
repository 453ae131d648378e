// Errors that persist (issue 20, SPEC 3.7, docs/errors.md): what a real deployment
// adds to the thesis's white-noise world and keeps for a whole run. Each term is a
// preference (err_*, all 0 by default), set together by the preset `errors=measured`
// (conf/errors/measured.xml, fitted by scripts/channel/fit_persistent.py):
//  * each anchor's survey error (the generator measures to the true anchor, the filter
//    knows the surveyed one) and its TDOA clock/synchronisation offset;
//  * per agent-anchor link a bias that varies smoothly with the tag's position (a
//    Gaussian-process field with squared-exponential correlation, drawn once per run
//    as random Fourier features) and a LOS range bias linear in the link's length;
//  * each radio's TWR antenna delay (or, calibrated, its residual).
// err_tdoa_calibration_file replaces the drawn anchor offsets with a constellation's measured ones
// (load_tdoa_calibration below; the real flights' twins, docs/real_flights.md) and may add a constant
// per ordered anchor pair; every other term stays drawn per seed.
// The accelerometer's attitude error, the flow deck's scale and gyro errors and the ToF
// bias live with their sensors (src/sensors/), fed by the same preferences.
// Immutable once built; null in the Scenario when every term is off, so errors=off
// draws nothing and changes no bit.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "uwbsim/params.h"

namespace uwbsim::errors {

/// Random Fourier features of one link's bias field b(p) = sigma sqrt(2/K) sum_k cos(w_k . p + phi_k):
/// a stationary field with variance sigma^2 and correlation exp(-(h / corr)^2) at distance h.
struct LinkField {
  static constexpr int kFeatures = 16;
  std::array<double, kFeatures> wx{}, wy{}, phase{};
  double amplitude = 0;  // sigma sqrt(2/K)
  double at(double x_m, double y_m) const;
};

/// The field of link (agent, anchor), drawn from its own stream (seed, agent, anchor, kErrLinkBias).
LinkField draw_link_field(const Params& p, uint64_t agent, int anchor);

/// A constellation's measured TDOA errors (err_tdoa_calibration_file): every anchor's offset (m) and,
/// optionally, a constant per ordered pair (a, b) added to d_ab on top of o_b - o_a (0 where not listed).
/// The file: '#' comments, the header `kind,a,b,offset_m`, then `anchor,<a>,,<m>` for each of the n
/// anchors (indices into the anchors preference, each exactly once) and any `pair,<a>,<b>,<m>` (a != b,
/// each ordered pair at most once); |m| <= 100. Anything else throws InputError naming file:line.
struct TdoaCalibration {
  std::vector<double> offset_m;  // [anchor]
  std::vector<double> pair_m;    // [a * n + b]
  bool has_pairs = false;
};
TdoaCalibration load_tdoa_calibration(const std::string& path, size_t n_anchors);

class ErrorModel {
 public:
  explicit ErrorModel(const Params& p);
  /// True when any error term of this module is on (otherwise the Scenario holds none).
  static bool any(const Params& p);

  /// Where anchor j really is (its surveyed position, in the preferences, plus its survey error).
  Point2 true_anchor(int j) const { return true_anchor_[static_cast<size_t>(j)]; }
  /// Anchor j's TDOA offset (m): d_ij carries offset(j) - offset(i). Drawn, or the calibration's.
  double anchor_offset_m(int j) const { return offset_m_[static_cast<size_t>(j)]; }
  /// The LOS geometry term of the pair (i, j): +b(sep) for i < j, -b(sep) for i > j (antisymmetric), plus
  /// the calibration's constant of the ordered pair (i, j) when err_tdoa_calibration_file lists one.
  double pair_bias_m(int i, int j) const {
    const double b = pair_bias_m_[static_cast<size_t>(std::min(i, j)) * n_anchors_ + static_cast<size_t>(std::max(i, j))];
    return (i < j ? b : -b) + (pair_const_m_.empty() ? 0.0 : pair_const_m_[static_cast<size_t>(i) * n_anchors_ + static_cast<size_t>(j)]);
  }
  /// The persistent part of the TWR range between radios a and b (antenna delays: negative = short).
  double twr_bias_m(int a, int b) const;
  bool link_fields() const { return link_sigma_m_ > 0; }

 private:
  std::vector<Point2> true_anchor_;
  std::vector<double> offset_m_;
  std::vector<double> delay_m_;  // per radio: the range bias it adds to each of its exchanges
  std::vector<double> pair_bias_m_;  // [min * n + max]: b(sep) of each anchor pair
  std::vector<double> pair_const_m_;  // [i * n + j]: the calibration's constant of the ordered pair (empty = none)
  size_t n_anchors_ = 0;
  double link_sigma_m_ = 0;
};

/// The persistent TDOA error of the pair (i, j) seen at true position (x, y): anchor offsets,
/// link fields (fields[j] - fields[i]) and the pair's LOS geometry term.
double tdoa_persistent_m(const ErrorModel& e, const std::vector<LinkField>& fields, int i, int j, double x_m, double y_m);

}  // namespace uwbsim::errors
