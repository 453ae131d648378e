#include "estimate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "../estimator/robust.h"
#include "../radio/channel/channel.h"
#include "uwbsim/ekf.h"
#include "uwbsim/error.h"
#include "uwbsim/measurement.h"

namespace uwbsim::realflight {
namespace {

std::string pair_key(const Inputs& in, const TdoaInput& d) {
  return std::to_string(in.anchor_ids[static_cast<size_t>(d.a)]) + "-" + std::to_string(in.anchor_ids[static_cast<size_t>(d.b)]);
}

double quantile_sorted(const std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double u = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] + u * (v[i + 1] - v[i]) : v[i];
}

// Flow in body axes with the gyro term (upstream mm_flow.c's predicted counts, written for our state):
//   n_bx = K T (R22 v_bx / z - w_y),  n_by = K T (R22 v_by / z + w_x),  v_b = R(-yaw) v_world
// K counts per radian. H is over (vx, vy); R as mm_flow.cpp (counts noise + rounding).
ScalarMeasurement flow_body(const Ekf& ekf, const FlowInput& f, int axis, double k_counts_per_rad, double sigma_counts) {
  const double c = std::cos(f.yaw_rad), s = std::sin(f.yaw_rad);
  const double g = k_counts_per_rad * f.frame_s * f.r22 / f.height_m;
  ScalarMeasurement m;
  if (axis == 0) {
    const double vb = c * ekf.vx() + s * ekf.vy();
    m.innovation = f.count_bx - (g * vb - k_counts_per_rad * f.frame_s * f.gyro_y_radps);
    m.H(2) = g * c;
    m.H(3) = g * s;
  } else {
    const double vb = -s * ekf.vx() + c * ekf.vy();
    m.innovation = f.count_by - (g * vb + k_counts_per_rad * f.frame_s * f.gyro_x_radps);
    m.H(2) = -g * s;
    m.H(3) = g * c;
  }
  m.r = sigma_counts * sigma_counts + 1.0 / 12.0;
  return m;
}

}  // namespace

PairStats pair_stats(std::vector<double> r) {
  PairStats p;
  p.n = static_cast<int64_t>(r.size());
  if (r.empty()) return p;
  std::sort(r.begin(), r.end());
  p.median_m = quantile_sorted(r, 0.5);
  double sum = 0;
  std::vector<double> dev(r.size()), ab(r.size());
  for (size_t i = 0; i < r.size(); ++i) {
    sum += r[i];
    dev[i] = std::fabs(r[i] - p.median_m);
    ab[i] = std::fabs(r[i]);
  }
  p.mean_m = sum / static_cast<double>(r.size());
  std::sort(dev.begin(), dev.end());
  std::sort(ab.begin(), ab.end());
  p.mad_sigma_m = 1.4826 * quantile_sorted(dev, 0.5);
  p.p95_abs_m = quantile_sorted(ab, 0.95);
  for (int k = 1; k <= 99; ++k) p.quantiles_m.push_back(quantile_sorted(r, k / 100.0));
  return p;
}

void FlightScorer::step(const StepInput& st, LogRow row) {
  const double ex = row.est_x_m, ey = row.est_y_m;
  if (!std::isfinite(ex) || !std::isfinite(ey) || !std::isfinite(row.pxx) || !std::isfinite(row.pyy))
    throw RunDiverged("flight " + in_.flight + ": the estimate at t = " + std::to_string(st.t_s) + " s is not a finite number");
  ++r_.steps;
  if (st.truth_airborne) {
    const double e1 = st.truth_tag_x_m - ex, e2 = st.truth_tag_y_m - ey;
    const double pxx = row.pxx, pxy = row.pxy, pyy = row.pyy, det = pxx * pyy - pxy * pxy;
    se_ += e1 * e1 + e2 * e2;
    nees_ += (pyy * e1 * e1 - 2 * pxy * e1 * e2 + pxx * e2 * e2) / det;
    errs_.push_back(std::sqrt(e1 * e1 + e2 * e2));
    air_s_ += st.dt_s;
    ++r_.airborne_steps;
  }
  if (keep_log_) {
    row.t_s = st.t_s;
    row.airborne = st.truth_airborne ? 1 : 0;
    row.true_x_m = st.truth_tag_x_m;
    row.true_y_m = st.truth_tag_y_m;
    row.true_z_m = st.truth_z_m;
    r_.log.push_back(row);
  }
}

void FlightScorer::finish() {
  FlightResult& r = r_;
  const Inputs& in = in_;
  if (r.airborne_steps == 0) throw InputError(in.flight, "", "no airborne step to score", "a flight above 0.3 m for a while");
  r.rmse_m = std::sqrt(se_ / static_cast<double>(r.airborne_steps));
  r.nees = nees_ / static_cast<double>(r.airborne_steps);
  std::sort(errs_.begin(), errs_.end());
  r.p95_err_m = quantile_sorted(errs_, 0.95);
  r.max_err_m = errs_.back();
  r.airborne_s = air_s_;
  r.duration_s = in.steps.back().t_s - in.takeoff_s;
  // Residuals against the truth per pair: the sensor's error, airborne, impossible values already dropped.
  std::map<std::string, std::vector<double>> res;
  std::vector<double> all;
  for (const TdoaInput& d : in.tdoa)
    if (d.truth_airborne) {
      res[pair_key(in, d)].push_back(d.truth_residual_m);
      all.push_back(d.truth_residual_m);
    }
  for (auto& [k, v] : res) r.pairs[k] = pair_stats(std::move(v));
  r.all_pairs = pair_stats(std::move(all));
}

FlightResult run_estimator(const Scenario& s, const Inputs& in, bool keep_log) {
  const auto wall0 = std::chrono::steady_clock::now();
  const Params& p = s.prefs;
  FlightResult r;
  FlightScorer score(in, keep_log, r);
  // Process noise of Ekf::predict for the flight's IMU: N samples per EKF step (SPEC 4, ekf.cpp).
  int64_t samples = 0;
  for (const StepInput& st : in.steps) samples += st.imu_samples;
  const double n = std::max(1.0, static_cast<double>(samples) / static_cast<double>(in.steps.size()));
  EkfNoise q;
  q.accel_var_per_step_mps2_2 =
      p.ekf_accel_noise_sigma_mps2 * p.ekf_accel_noise_sigma_mps2 / n + p.ekf_accel_model_mps2 * p.ekf_accel_model_mps2;
  q.bias_walk_var_per_s = p.ekf_bias_walk_mps2_sqrt_s * p.ekf_bias_walk_mps2_sqrt_s;

  Ekf ekf;
  ekf.init(in.init_x_m, in.init_y_m, 0.0, 0.0, p.ekf_init_sigma_pos_m, p.ekf_init_sigma_vel_mps, p.ekf_accel_bias_sigma_mps2);
  ekf.set_consider(ConsiderModel::from(p, static_cast<int>(in.anchors.size())));  // none unless told (docs/errors.md)
  RobustState rst, rst_flow;
  RobustCounts rc;
  TdoaRecovery recovery;  // ekf_tdoa_recover_sigma (robust=off only; off unless set)
  recovery.sigma = p.ekf_tdoa_recover_sigma;
  recovery.after = p.ekf_tdoa_recover_after;
  const RobustSettings& robust = *s.robust;
  const bool map_aware = robust.mode == RobustMode::kNlosMap && s.channel;
  const double sigma = p.ekf_sigma_tdoa_m;
  for (const StepInput& st : in.steps) {
    ekf.predict(st.ax_mps2, st.ay_mps2, st.dt_s, q);
    for (uint32_t k = st.tdoa_begin; k < st.tdoa_end; ++k) {
      const TdoaInput& d = in.tdoa[k];
      const Vec3& a = in.anchors[static_cast<size_t>(d.a)];
      const Vec3& b = in.anchors[static_cast<size_t>(d.b)];
      // Tag = body + lever: the model at the body state with the anchors shifted by -lever (the same h and H).
      // d = |p - a_B| - |p - a_A|: the simulator's d_ij with i = A, j = B.
      const double ax = a.x - st.lever_x_m, ay = a.y - st.lever_y_m, bx = b.x - st.lever_x_m, by = b.y - st.lever_y_m;
      const double dza = st.tag_z_m - a.z, dzb = st.tag_z_m - b.z;
      bool ok;
      if (robust.mode == RobustMode::kOff) {
        ok = mm_tdoa_update(ekf, ax, ay, bx, by, d.d_m, sigma, p.gate_sigma, dza, dzb, p.ekf_tdoa_iterations, d.a,
                            d.b, &recovery) == UpdateOutcome::kApplied;
      } else {
        const auto m = mm_tdoa(ekf.x(), ax, ay, bx, by, d.d_m, sigma, dza, dzb);
        NlosPrior map;
        if (map_aware) {
          // In 3-D (issue 19): the tag at its height, the anchors at theirs, as the twin draws the links.
          const auto e = s.channel->tdoa_error_prior_3d({ekf.px() + st.lever_x_m, ekf.py() + st.lever_y_m, st.tag_z_m},
                                                        {a.x, a.y, a.z}, {b.x, b.y, b.z});
          map = {e.mean_m, e.variance_m2, e.nlos};
        }
        ok = m && robust_update(ekf, *m, 0.0, robust, rst, rc, robust_nlos_prior(robust, map)) == UpdateOutcome::kApplied;
      }
      ++(ok ? r.tdoa_applied : r.tdoa_rejected);
    }
    for (uint32_t k = st.flow_begin; k < st.flow_end; ++k) {
      const FlowInput& f = in.flow[k];
      if (!(f.frame_s > 0) || !(f.height_m >= 0.08) || (f.count_bx == 0 && f.count_by == 0) ||
          std::fabs(f.count_bx) >= 100 || std::fabs(f.count_by) >= 100) {
        ++r.flow_dropped;  // the driver's limits (flow.h): no height, no motion bit, an outlier count
        continue;
      }
      bool ok = true;
      for (int axis = 0; axis < 2; ++axis) {
        const ScalarMeasurement m = flow_body(ekf, f, axis, p.real_flow_counts_per_rad, p.ekf_flow_sigma_counts);
        ok = ekf.update(m.innovation, m.H, m.r, p.gate_sigma) == UpdateOutcome::kApplied && ok;
      }
      ++(ok ? r.flow_applied : r.flow_rejected);
    }
    const double ex = ekf.px() + st.lever_x_m, ey = ekf.py() + st.lever_y_m;
    score.step(st, {st.t_s, 0, 0, 0, ex, ey, ekf.pxx(), ekf.pxy(), ekf.pyy(), ekf.vx(), ekf.vy(), ekf.bx(), ekf.by(), st.tag_z_m, 0});
  }
  score.finish();
  r.tdoa_downweighted = static_cast<int64_t>(rc.downweighted);
  r.tdoa_recovered = static_cast<int64_t>(rc.recovered) + recovery.widened;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

namespace {
std::string esc(const std::string& t) {
  std::string o;
  for (char c : t) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}
void stats_json(std::ostringstream& o, const PairStats& p) {
  o << "{\"n\": " << p.n << ", \"median_m\": " << p.median_m << ", \"mad_sigma_m\": " << p.mad_sigma_m
    << ", \"p95_abs_m\": " << p.p95_abs_m << ", \"mean_m\": " << p.mean_m << ", \"quantiles_m\": [";
  for (size_t i = 0; i < p.quantiles_m.size(); ++i) o << (i ? ", " : "") << p.quantiles_m[i];
  o << "]}";
}
}  // namespace

std::string result_json(const Scenario& s, const FlightResult& r) {
  const Inputs& in = *r.inputs;
  const Params& p = s.prefs;
  std::ostringstream o;
  o.precision(10);
  o << "{\n  \"flight\": \"" << esc(r.flight) << "\",\n  \"source\": \"" << r.source << "\",\n";
  if (r.source == "twin") o << "  \"seed\": " << r.seed << ",\n";
  o << "  \"estimator\": \"" << esc(r.estimator) << "\",\n  \"robust\": \"" << p.robust << "\",\n  \"flow\": \"" << p.flow
    << "\",\n  \"height_source\": \"" << esc(r.height_source)
    << "\",\n  \"channel\": \"" << p.channel << "\",\n  \"rmse_m\": " << r.rmse_m << ",\n  \"nees\": " << r.nees
    << ",\n  \"p95_err_m\": " << r.p95_err_m << ",\n  \"max_err_m\": " << r.max_err_m << ",\n  \"airborne_s\": " << r.airborne_s
    << ",\n  \"takeoff_s\": " << r.takeoff_s << ",\n  \"filter_s\": " << r.duration_s << ",\n  \"steps\": " << r.steps
    << ",\n  \"airborne_steps\": " << r.airborne_steps << ",\n  \"tdoa_rows\": " << in.tdoa_rows
    << ",\n  \"tdoa_before_takeoff\": " << in.tdoa_before_takeoff << ",\n  \"tdoa_impossible\": " << in.tdoa_impossible
    << ",\n  \"tdoa_after_end\": " << in.tdoa_after_end << ",\n  \"tdoa_applied\": " << r.tdoa_applied
    << ",\n  \"tdoa_rejected\": " << r.tdoa_rejected << ",\n  \"tdoa_downweighted\": " << r.tdoa_downweighted
    << ",\n  \"tdoa_recovered\": " << r.tdoa_recovered << ",\n  \"tof_invalid\": " << in.tof_invalid
    << ",\n  \"flow_applied\": " << r.flow_applied << ",\n  \"flow_rejected\": " << r.flow_rejected
    << ",\n  \"flow_dropped\": " << r.flow_dropped;
  if (r.estimator == "crazyflie") o << ",\n  \"tof_applied\": " << r.tof_applied << ",\n  \"tof_dropped\": " << r.tof_dropped
      << ",\n  \"filter_resets\": " << r.filter_resets;
  o << ",\n  \"residual_all\": ";
  stats_json(o, r.all_pairs);
  o << ",\n  \"residual_per_pair\": {";
  bool first = true;
  for (const auto& [k, v] : r.pairs) {
    o << (first ? "\n    \"" : ",\n    \"") << k << "\": ";
    stats_json(o, v);
    first = false;
  }
  o << "\n  },\n  \"wall_s\": " << r.wall_s << "\n}\n";
  return o.str();
}

std::string result_log_csv(const FlightResult& r) {
  std::string out =
      "t_s,airborne,true_x_m,true_y_m,est_x_m,est_y_m,pxx_m2,pxy_m2,pyy_m2,est_vx_mps,est_vy_mps,bias_x_mps2,bias_y_mps2,"
      "tag_z_m,true_z_m\n";
  char b[512];
  for (const LogRow& x : r.log) {
    std::snprintf(b, sizeof b, "%.6f,%d,%.6f,%.6f,%.6f,%.6f,%.9g,%.9g,%.9g,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f\n", x.t_s, x.airborne,
                  x.true_x_m, x.true_y_m, x.est_x_m, x.est_y_m, x.pxx, x.pxy, x.pyy, x.vx, x.vy, x.bx, x.by, x.tag_z_m,
                  x.true_z_m);
    out += b;
  }
  return out;
}

std::string result_table(const FlightResult& r) {
  char b[512];
  std::snprintf(b, sizeof b,
                "%s (%s, %s): rmse %.4f m  nees %.3f  p95 |e| %.3f m  airborne %.1f s  tdoa applied %lld rejected %lld  "
                "flow applied %lld  residual median %.3f MAD-sigma %.3f m\n",
                r.flight.c_str(), r.source.c_str(), r.estimator.c_str(), r.rmse_m, r.nees, r.p95_err_m, r.airborne_s,
                static_cast<long long>(r.tdoa_applied), static_cast<long long>(r.tdoa_rejected),
                static_cast<long long>(r.flow_applied), r.all_pairs.median_m, r.all_pairs.mad_sigma_m);
  return b;
}

}  // namespace uwbsim::realflight
