#include "inputs.h"

#include <algorithm>
#include <cmath>

#include "attitude.h"
#include "uwbsim/error.h"

namespace uwbsim::realflight {

double norm3(double dx, double dy, double dz) { return std::sqrt(dx * dx + dy * dy + dz * dz); }

double tdoa_model_m(const Vec3& p, const Vec3& a, const Vec3& b) {
  return norm3(p.x - b.x, p.y - b.y, p.z - b.z) - norm3(p.x - a.x, p.y - a.y, p.z - a.z);
}

BuildSettings build_settings(const Params& p) {
  BuildSettings b;
  b.ekf_hz = p.ekf_hz;
  b.height_m = p.real_height_m;
  b.takeoff_m = p.real_takeoff_m;
  b.rest_s = p.real_rest_s;
  b.flow = p.flow == "on";
  return b;
}

namespace {

// The body height the drone knows at one time: the ToF tilt-corrected, or the commanded height reached by
// the IMU's own vertical integration on the climb.
class HeightSource {
 public:
  HeightSource(const Flight& f, const BuildSettings& b, const std::vector<Quat>& q, const std::vector<double>& z_imu,
               const std::vector<double>& vz_imu)
      : f_(f), b_(b), q_(q), z_imu_(z_imu), vz_imu_(vz_imu) {}
  // `i`: the IMU sample at or before t (its attitude tilts the ToF).
  double at(double t, size_t i, int64_t* invalid) {
    if (b_.height_m > 0) {
      // The climb ends at the commanded height, or at its apex (the vertical velocity turns) above half of it.
      if (!reached_ && (z_imu_[i] >= b_.height_m || (z_imu_[i] > 0.5 * b_.height_m && vz_imu_[i] <= 0))) reached_ = true;
      return reached_ ? b_.height_m : std::max(0.0, z_imu_[i]);
    }
    while (next_ < f_.tof.size() && f_.tof[next_].t_s <= t) {
      const double r = f_.tof[next_].range_m;
      ++next_;
      // VL53L1x: a reading of 0 or beyond its 4 m range is no reading (the driver drops it).
      if (r > 0 && r < 4.0) {
        range_ = r;
        have_ = true;
      } else if (invalid) {
        ++*invalid;
      }
    }
    return have_ ? range_ * r22_of(q_[i]) : 0.0;
  }

 private:
  const Flight& f_;
  const BuildSettings& b_;
  const std::vector<Quat>& q_;
  const std::vector<double>& z_imu_;
  const std::vector<double>& vz_imu_;
  size_t next_ = 0;
  double range_ = 0;
  bool have_ = false, reached_ = false;
};

}  // namespace

Inputs from_flight(const Flight& f, const BuildSettings& b, const std::string& where) {
  if (b.height_m <= 0 && !f.has_tof)
    throw InputError(where, "real_height_m", "the flight " + f.name + " has no tof.csv, so its height is unknown",
                     "its commanded flight height, e.g. --set real_height_m=1.5 (docs/real_flights.md)");
  if (b.flow && !f.has_flow)
    throw InputError(where, "flow", "flow=on but the flight " + f.name + " has no flow.csv", "flow=off for this flight");
  Inputs in;
  in.flight = f.name;
  in.source = "real";
  for (const Anchor& a : f.anchors) {
    in.anchors.push_back(a.p_m);
    in.anchor_ids.push_back(a.id);
  }
  in.height_source = b.height_m > 0 ? "commanded " + std::to_string(b.height_m) + " m (IMU climb)" : "tof";

  // Rest: gyro bias and gravity from the first rest_s of the log (the Crazyflie calibrates at rest too).
  const std::vector<ImuSample>& imu = f.imu;
  const double t_rest = imu.front().t_s + b.rest_s;
  Vec3 gb, am;
  int n_rest = 0;
  for (const ImuSample& s : imu) {
    if (s.t_s > t_rest) break;
    gb = {gb.x + s.gyro_radps.x, gb.y + s.gyro_radps.y, gb.z + s.gyro_radps.z};
    am = {am.x + s.acc_mps2.x, am.y + s.acc_mps2.y, am.z + s.acc_mps2.z};
    ++n_rest;
  }
  if (n_rest < 10)
    throw InputError(f.dir + "/imu.csv", "t_s", "fewer than 10 samples in the first " + std::to_string(b.rest_s) + " s",
                     "the drone at rest at the log's start (real_rest_s)");
  gb = {gb.x / n_rest, gb.y / n_rest, gb.z / n_rest};
  am = {am.x / n_rest, am.y / n_rest, am.z / n_rest};
  const double g_rest = norm3(am.x, am.y, am.z);

  // Attitude, world-frame acceleration (gravity removed) and the vertical integration, per IMU sample.
  Mahony att;
  att.init_from_accel(am);
  std::vector<Quat> q(imu.size());
  std::vector<Vec3> aw(imu.size());
  std::vector<double> z_imu(imu.size(), 0.0), vz_imu(imu.size(), 0.0);
  double vz = 0, z = 0;
  for (size_t i = 0; i < imu.size(); ++i) {
    const double dt = i ? imu[i].t_s - imu[i - 1].t_s : 0.0;
    const Vec3 w{imu[i].gyro_radps.x - gb.x, imu[i].gyro_radps.y - gb.y, imu[i].gyro_radps.z - gb.z};
    if (dt > 0) att.update(w, imu[i].acc_mps2, dt);
    q[i] = att.q();
    const Vec3 a = rotate(q[i], imu[i].acc_mps2);
    aw[i] = {a.x, a.y, a.z - g_rest};
    if (imu[i].t_s > t_rest) {
      vz += aw[i].z * dt;
      z += vz * dt;
    }
    z_imu[i] = z;
    vz_imu[i] = vz;
  }

  // Take-off: the first IMU time after the rest whose height exceeds takeoff_m.
  HeightSource hs(f, b, q, z_imu, vz_imu);
  size_t i0 = 0;
  for (size_t i = 0; i < imu.size(); ++i) {
    if (imu[i].t_s <= t_rest) continue;
    if (hs.at(imu[i].t_s, i, nullptr) > b.takeoff_m) {
      i0 = i;
      break;
    }
  }
  if (i0 == 0)
    throw InputError(f.dir, "real_takeoff_m", "no take-off found: the height never exceeds " + std::to_string(b.takeoff_m) + " m",
                     "a flight that takes off (docs/real_flights.md)");
  in.takeoff_s = imu[i0].t_s;
  size_t th = 0;
  const PoseSample p0 = truth_at(f, in.takeoff_s, th);
  in.init_x_m = p0.p_m.x;
  in.init_y_m = p0.p_m.y;

  // Steps of 1/ekf_hz from take-off to the last IMU sample.
  HeightSource height(f, b, q, z_imu, vz_imu);
  const double T = 1.0 / b.ekf_hz;
  size_t ii = i0 + 1, it = 0, ifl = 0;
  in.tdoa_rows = static_cast<int64_t>(f.tdoa.size());
  while (it < f.tdoa.size() && f.tdoa[it].t_s <= in.takeoff_s) {
    ++in.tdoa_before_takeoff;
    ++it;
  }
  in.flow_rows = static_cast<int64_t>(f.flow.size());
  double last_flow_t = in.takeoff_s;
  while (ifl < f.flow.size() && f.flow[ifl].t_s <= in.takeoff_s) {
    last_flow_t = f.flow[ifl].t_s;
    ++in.flow_before_takeoff;
    ++ifl;
  }
  size_t last_i = i0;
  for (int64_t k = 1;; ++k) {
    const double t1 = in.takeoff_s + static_cast<double>(k) * T, t0 = t1 - T;
    if (t1 > imu.back().t_s) break;
    StepInput s;
    s.t_s = t1;
    s.dt_s = T;
    double sx = 0, sy = 0;
    while (ii < imu.size() && imu[ii].t_s <= t1) {
      sx += aw[ii].x;
      sy += aw[ii].y;
      ++s.imu_samples;
      last_i = ii;
      ++ii;
    }
    if (s.imu_samples > 0) {
      s.ax_mps2 = sx / s.imu_samples;
      s.ay_mps2 = sy / s.imu_samples;
    } else if (!in.steps.empty()) {  // an IMU gap: hold the last reading (counted in imu_samples = 0)
      s.ax_mps2 = in.steps.back().ax_mps2;
      s.ay_mps2 = in.steps.back().ay_mps2;
    }
    const double hb = height.at(t1, last_i, &in.tof_invalid);
    const Vec3 lw = rotate(q[last_i], kTagLeverBody_m);
    s.tag_z_m = hb + lw.z;
    s.lever_x_m = lw.x;
    s.lever_y_m = lw.y;
    const PoseSample tp = truth_at(f, t1, th);
    const Vec3 tl = rotate(tp.q, kTagLeverBody_m);
    s.truth_tag_x_m = tp.p_m.x + tl.x;
    s.truth_tag_y_m = tp.p_m.y + tl.y;
    s.truth_z_m = tp.p_m.z;
    s.truth_airborne = tp.p_m.z > kAirborneTruthZ_m;

    s.tdoa_begin = static_cast<uint32_t>(in.tdoa.size());
    for (; it < f.tdoa.size() && f.tdoa[it].t_s <= t1; ++it) {
      const TdoaSample& m = f.tdoa[it];
      const int a = f.anchor_index(m.id_a), bb = f.anchor_index(m.id_b);
      const Vec3 &pa = in.anchors[static_cast<size_t>(a)], &pb = in.anchors[static_cast<size_t>(bb)];
      // |d| can never exceed the anchors' baseline (triangle inequality): such a value is no measurement.
      if (std::fabs(m.tdoa_m) > norm3(pa.x - pb.x, pa.y - pb.y, pa.z - pb.z)) {
        ++in.tdoa_impossible;
        continue;
      }
      TdoaInput d;
      d.t_s = m.t_s;
      d.a = a;
      d.b = bb;
      d.d_m = m.tdoa_m;
      size_t h2 = th;
      const PoseSample pm = truth_at(f, m.t_s, h2);
      const Vec3 ml = rotate(pm.q, kTagLeverBody_m);
      d.truth_residual_m = m.tdoa_m - tdoa_model_m({pm.p_m.x + ml.x, pm.p_m.y + ml.y, pm.p_m.z + ml.z}, pa, pb);
      d.truth_airborne = pm.p_m.z > kAirborneTruthZ_m;
      in.tdoa.push_back(d);
    }
    s.tdoa_end = static_cast<uint32_t>(in.tdoa.size());

    s.flow_begin = static_cast<uint32_t>(in.flow.size());
    for (; ifl < f.flow.size() && f.flow[ifl].t_s <= t1; ++ifl) {
      const FlowSample& m = f.flow[ifl];
      FlowInput fi;
      fi.t_s = m.t_s;
      fi.frame_s = m.t_s - last_flow_t;
      last_flow_t = m.t_s;
      fi.count_bx = -m.dpixel_y;
      fi.count_by = -m.dpixel_x;
      // Mean body rates over the frame from the IMU (bias removed).
      double gx = 0, gy = 0;
      int n = 0;
      for (size_t j = last_i + 1; j-- > 0;) {
        if (imu[j].t_s <= fi.t_s - fi.frame_s) break;
        gx += imu[j].gyro_radps.x - gb.x;
        gy += imu[j].gyro_radps.y - gb.y;
        ++n;
      }
      fi.gyro_x_radps = n ? gx / n : 0.0;
      fi.gyro_y_radps = n ? gy / n : 0.0;
      fi.yaw_rad = yaw_of(q[last_i]);
      fi.r22 = r22_of(q[last_i]);
      fi.height_m = hb;
      if (b.flow) in.flow.push_back(fi);
    }
    s.flow_end = static_cast<uint32_t>(in.flow.size());
    in.steps.push_back(s);
    (void)t0;
  }
  in.tdoa_after_end = static_cast<int64_t>(f.tdoa.size() - it);
  if (in.steps.empty())
    throw InputError(f.dir + "/imu.csv", "t_s", "no IMU sample after the take-off", "the flight's IMU until it lands");
  return in;
}

}  // namespace uwbsim::realflight
