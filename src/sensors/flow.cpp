// Flowdeck v2 generator (issue 15): PMW3901 pixel counts from the true
// displacement and height, VL53L1x height readings; see flow.h for the model.
#include "flow.h"

#include <cmath>
#include <cstdlib>

namespace uwbsim {

double flow_counts_per_m(double height_m) {
  return flowdeck::kCountsPerPixel * flowdeck::kPixels / (flowdeck::kThetaPix * height_m);
}

double tof_sigma_m(double height_m) {
  using namespace flowdeck;
  // sigma(z) = a (1 + exp(k (z - zA))), k = ln(sigma_B / a) / (zB - zA)
  static const double k = std::log(kTofSigmaB_m / kTofSigmaA_m) / (kTofPointB_m - kTofPointA_m);
  return kTofSigmaA_m * (1.0 + std::exp(k * (height_m - kTofPointA_m)));
}

FlowReading flow_frame(const FlowDeckParams& p, double dx_m, double dy_m, double height_m, double frame_s, Rng& rng) {
  FlowReading r;
  r.frame_s = frame_s;
  // Both axes' noise is drawn on every frame, valid or not, so the stream's use never depends on the path.
  const double wx = rng.normal(p.sigma_counts), wy = rng.normal(p.sigma_counts);
  if (height_m < flowdeck::kMinHeight_m) {
    r.drop = FlowDrop::kTooLow;
    return r;
  }
  if (std::hypot(dx_m, dy_m) / (height_m * frame_s) > flowdeck::kMaxRate_radps) {
    r.drop = FlowDrop::kTooFast;
    return r;
  }
  // n = C (N / theta) dx / z + w, reported as an integer count (issue 15; upstream mm_flow.c's h without the gyro term).
  const double c = flow_counts_per_m(height_m);
  const double nx = std::nearbyint(c * dx_m + wx), ny = std::nearbyint(c * dy_m + wy);
  if (std::fabs(nx) >= flowdeck::kOutlierCounts || std::fabs(ny) >= flowdeck::kOutlierCounts) {
    r.drop = FlowDrop::kOutlier;
    return r;
  }
  r.count_x = static_cast<int>(nx);
  r.count_y = static_cast<int>(ny);
  if (r.count_x == 0 && r.count_y == 0) r.drop = FlowDrop::kNoMotion;
  return r;
}

TofReading tof_read(double height_m, Rng& rng) {
  TofReading r;
  const double w = rng.normal(tof_sigma_m(height_m));
  if (height_m > flowdeck::kTofMaxRange_m) return r;  // beyond the VL53L1x's range: no reading
  r.height_m = height_m + w;
  r.valid = r.height_m > 0.0;
  return r;
}

FlowDeck::FlowDeck(const Scenario& s, uint64_t id)
    : flow_rng_(s.prefs.seed, id, Purpose::kFlowNoise), tof_rng_(s.prefs.seed, id, Purpose::kTofNoise) {
  p_.sigma_counts = s.prefs.flow_sigma_counts;
  p_.flow_ticks = s.ticks_per_flow;
  p_.tof_ticks = s.ticks_per_tof;
  p_.tick_s = s.dt_s;
  const Params& q = s.prefs;
  if (q.err_flow_scale_sigma > 0 || q.err_flow_scale_mean != 0 || q.err_flow_gyro_bias_radps > 0 ||
      q.err_flow_gyro_scale != 0 || q.err_tof_bias_m != 0) {
    p_.errors = true;
    Rng r(q.seed, id, Purpose::kErrFlow);
    p_.scale = 1.0 + q.err_flow_scale_mean + r.normal(q.err_flow_scale_sigma);
    p_.gyro_bias_x_radps = r.normal(q.err_flow_gyro_bias_radps);
    p_.gyro_bias_y_radps = r.normal(q.err_flow_gyro_bias_radps);
    p_.gyro_scale = q.err_flow_gyro_scale;
    p_.tof_bias_m = q.err_tof_bias_m;
  }
}

FlowDeck::Output FlowDeck::step(int64_t t, double x_m, double y_m, double height_m, double roll_rad, double pitch_rad) {
  Output out;
  const int64_t end = t + 1;  // the state given is the one at the end of tick t
  if (end % p_.flow_ticks == 0) {
    const double frame_s = p_.flow_ticks * p_.tick_s;
    double dx = x_m - x0_m_, dy = y_m - y0_m_;
    if (p_.errors) {
      // Issue 20: the deck's scale error, and the rotation its gyro compensation leaves (bias, factor error),
      // as the equivalent displacement at height z (a pitch-up rotation reads as motion along -x, roll along +y).
      dx = p_.scale * dx + height_m * (p_.gyro_bias_x_radps * frame_s - p_.gyro_scale * (pitch_rad - pitch0_rad_));
      dy = p_.scale * dy + height_m * (p_.gyro_bias_y_radps * frame_s + p_.gyro_scale * (roll_rad - roll0_rad_));
      roll0_rad_ = roll_rad;
      pitch0_rad_ = pitch_rad;
    }
    flow_ = flow_frame(p_, dx, dy, height_m, frame_s, flow_rng_);
    x0_m_ = x_m;
    y0_m_ = y_m;
    out.flow = true;
  }
  if (end % p_.tof_ticks == 0) {
    tof_ = tof_read(height_m, tof_rng_);
    if (p_.errors && tof_.valid) tof_.height_m += p_.tof_bias_m;
    out.tof = true;
  }
  return out;
}

}  // namespace uwbsim
