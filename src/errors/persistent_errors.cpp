#include "errors/persistent_errors.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/text.h"
#include "uwbsim/error.h"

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

namespace {

const char* const kCalKey = "err_tdoa_calibration_file";
const char* const kCalHeader = "kind,a,b,offset_m";

}  // namespace

TdoaCalibration load_tdoa_calibration(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, kCalKey, "cannot open the TDOA calibration file", "a readable file of kind,a,b,offset_m rows");
  if (n == 0) throw InputError(path, kCalKey, "the anchors preference is empty", "anchors for the calibration's offsets");
  TdoaCalibration cal;
  cal.offset_m.assign(n, 0.0);
  cal.pair_m.assign(n * n, 0.0);
  std::vector<int> anchor_line(n, 0), pair_line(n * n, 0);
  std::string line;
  int lineno = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = path + ":" + std::to_string(lineno);
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line != kCalHeader) throw InputError(where, kCalKey, "'" + line + "' is not the header", std::string("the header ") + kCalHeader);
      header = true;
      continue;
    }
    const std::vector<std::string> f = split_fields(line);
    if (f.size() != 4)
      throw InputError(where, kCalKey, std::to_string(f.size()) + " fields", "4 fields: kind,a,b,offset_m");
    auto index = [&](const std::string& s, const char* col) {
      char* end = nullptr;
      errno = 0;
      const long v = s.empty() ? -1 : std::strtol(s.c_str(), &end, 10);
      if (s.empty() || *end != '\0' || errno != 0 || v < 0 || static_cast<size_t>(v) >= n)
        throw InputError(where, kCalKey, std::string("column ") + col + " '" + s + "' is not an anchor index",
                         "an integer 0 .. " + std::to_string(n - 1) + " (the anchors preference has " + std::to_string(n) + ")");
      return static_cast<size_t>(v);
    };
    char* end = nullptr;
    errno = 0;
    const double m = f[3].empty() ? 0.0 : std::strtod(f[3].c_str(), &end);
    if (f[3].empty() || *end != '\0' || errno != 0 || !std::isfinite(m) || std::fabs(m) > 100)
      throw InputError(where, kCalKey, "column offset_m '" + f[3] + "' is not an offset", "a number of metres in -100 .. 100");
    if (f[0] == "anchor") {
      const size_t a = index(f[1], "a");
      if (!f[2].empty()) throw InputError(where, kCalKey, "an anchor row with column b '" + f[2] + "'", "anchor,<a>,,<offset_m>");
      if (anchor_line[a])
        throw InputError(where, kCalKey, "anchor " + f[1] + " listed twice (first on line " + std::to_string(anchor_line[a]) + ")",
                         "each anchor once");
      anchor_line[a] = lineno;
      cal.offset_m[a] = m;
    } else if (f[0] == "pair") {
      const size_t a = index(f[1], "a"), b = index(f[2], "b");
      if (a == b) throw InputError(where, kCalKey, "a pair of anchor " + f[1] + " with itself", "two different anchors");
      int& seen = pair_line[a * n + b];
      if (seen)
        throw InputError(where, kCalKey, "pair " + f[1] + "," + f[2] + " listed twice (first on line " + std::to_string(seen) + ")",
                         "each ordered pair at most once");
      seen = lineno;
      cal.pair_m[a * n + b] = m;
      cal.has_pairs = true;
    } else {
      throw InputError(where, kCalKey, "kind '" + f[0] + "'", "anchor or pair");
    }
  }
  if (!header) throw InputError(path, kCalKey, "no header line (an empty file?)", std::string("the header ") + kCalHeader);
  for (size_t a = 0; a < n; ++a)
    if (!anchor_line[a])
      throw InputError(path, kCalKey, "anchor " + std::to_string(a) + " has no offset",
                       "an anchor row for each of the " + std::to_string(n) + " anchors");
  return cal;
}

bool ErrorModel::any(const Params& p) {
  return !p.err_tdoa_calibration_file.empty() || p.err_anchor_survey_sigma_m > 0 || p.err_tdoa_anchor_offset_sigma_m > 0 || p.err_link_bias_sigma_m > 0 ||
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
    if (p.err_tdoa_anchor_offset_sigma_m > 0 && p.err_tdoa_calibration_file.empty()) {
      Rng r(p.seed, j, Purpose::kErrAnchorOffset);
      offset_m_[j] = r.normal(p.err_tdoa_anchor_offset_sigma_m);
    }
  }
  // The constellation's measured offsets (and pair constants) in place of the draws: the same for every seed.
  if (!p.err_tdoa_calibration_file.empty()) {
    TdoaCalibration cal = load_tdoa_calibration(p.err_tdoa_calibration_file, n);
    offset_m_ = std::move(cal.offset_m);
    if (cal.has_pairs) pair_const_m_ = std::move(cal.pair_m);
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
