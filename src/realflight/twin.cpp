#include "twin.h"

#include <algorithm>
#include <cmath>

#include "../errors/persistent_errors.h"
#include "../radio/channel/channel.h"
#include "../radio/tdoa_measurement.h"
#include "../sensors/accelerometer.h"
#include "../sensors/flow.h"
#include "attitude.h"
#include "uwbsim/error.h"
#include "uwbsim/rng.h"

namespace uwbsim::realflight {

std::vector<Waypoint> truth_waypoints(const Flight& f, bool height) {
  std::vector<Waypoint> w;
  size_t h = 0;
  const double t0 = f.truth.front().t_s, t1 = f.truth.back().t_s;
  for (int64_t k = 0;; ++k) {
    double t = t0 + static_cast<double>(k) * kTwinKnot_s;
    const bool last = t >= t1;
    if (last) t = t1;
    const PoseSample p = truth_at(f, t, h);
    w.push_back(height ? Waypoint{t, p.p_m.z, 0.0} : Waypoint{t, p.p_m.x, p.p_m.y});
    if (last) break;
    if (t1 - t < 0.5 * kTwinKnot_s) {  // the last knot at the truth's end, never closer than half a spacing
      const PoseSample e = f.truth.back();
      w.push_back(height ? Waypoint{t1, e.p_m.z, 0.0} : Waypoint{t1, e.p_m.x, e.p_m.y});
      break;
    }
  }
  return w;
}

std::string obstacles_preference(const Flight& f, const std::string& where) {
  std::string out;
  for (const FlightObstacle& o : f.obstacles) {
    std::string m;
    if (o.name.find("wood") != std::string::npos) m = "wooden_shelf";
    else if (o.name.find("plastic") != std::string::npos) m = "plastic";
    else if (o.name.find("metal") != std::string::npos) m = "metal";
    else
      throw InputError(where + "/obstacles.csv", "obstacle", "no channel material for '" + o.name + "'",
                       "a name containing wood, plastic or metal (docs/real_flights.md)");
    if (!out.empty()) out += " | ";
    out += m + ": ";
    for (const Vec3& c : o.corners) out += std::to_string(c.x) + "," + std::to_string(c.y) + "; ";
    out += std::to_string(o.corners.front().x) + "," + std::to_string(o.corners.front().y);
    // Issue 19: the obstacle as the prism obstacles.csv gives (z_bottom_m..z_top_m, checked by load_flight).
    out += " @ " + std::to_string(o.z_bottom_m) + "," + std::to_string(o.z_top_m);
  }
  return out;
}

Inputs twin_inputs(const Scenario& s, const Flight& f, const BuildSettings& b, const std::string& where) {
  if (b.height_m <= 0 && !f.has_tof)
    throw InputError(where, "real_height_m", "the flight " + f.name + " has no tof.csv, so its height is unknown",
                     "its commanded flight height, e.g. --set real_height_m=1.5 (docs/real_flights.md)");
  if (b.flow && !f.has_flow)
    throw InputError(where, "flow", "flow=on but the flight " + f.name + " has no flow.csv", "flow=off for this flight");
  const Params& p = s.prefs;
  const Trajectory path(truth_waypoints(f, false)), zpath(truth_waypoints(f, true));
  Inputs in;
  in.flight = f.name;
  in.source = "twin";
  for (const Anchor& a : f.anchors) {
    in.anchors.push_back(a.p_m);
    in.anchor_ids.push_back(a.id);
  }
  in.height_source = b.height_m > 0 ? "commanded " + std::to_string(b.height_m) + " m (true climb)" : "tof";
  // The twin's sensors, each on its own stream (agent 0): accelerometer (SPEC 3.4), TDOA (3.5/3.6), ToF, flow.
  // The accelerometer is the simulator's (noise, bias, walk and, with errors=measured, the attitude error's
  // gravity leak), sampled at the flight's IMU times (~1 kHz = sim_hz).
  Accelerometer accel(s, 0);
  Rng tdoa(p.seed, 0, Purpose::kTdoaNoise), chan(p.seed, 0, Purpose::kChannelTdoa), tof(p.seed, 0, Purpose::kTofNoise),
      flow(p.seed, 0, Purpose::kFlowNoise);
  // Errors that persist (issue 20, src/errors/): anchor survey and clock offsets, link bias fields, LOS pair bias.
  std::vector<errors::LinkField> fields;
  if (s.errors && s.errors->link_fields())
    for (int j = 0; j < static_cast<int>(f.anchors.size()); ++j) fields.push_back(errors::draw_link_field(p, 0, j));

  auto tag_at = [&](double t, size_t& h, Quat* q_out) {
    const TrajSample xy = path.sample(t), zz = zpath.sample(t);
    const PoseSample att = truth_at(f, t, h);
    const Vec3 l = rotate(att.q, kTagLeverBody_m);
    if (q_out) *q_out = att.q;
    return Vec3{xy.x_m + l.x, xy.y_m + l.y, zz.x_m + l.z};
  };
  // Height source: the ToF (true height / R22 + its noise, read back with R22) or the commanded height
  // reached on the true climb.
  size_t itof = 0;
  double tof_h = 0;
  bool tof_have = false, reached = false;
  auto height_at = [&](double t, size_t& h) {
    const TrajSample zs = zpath.sample(t);
    const double zt = zs.x_m;
    if (b.height_m > 0) {  // the real replay's rule (inputs.cpp) on the true climb
      if (!reached && (zt >= b.height_m || (zt > 0.5 * b.height_m && zs.vx_mps <= 0))) reached = true;
      return reached ? b.height_m : std::max(0.0, zt);
    }
    while (itof < f.tof.size() && f.tof[itof].t_s <= t) {
      const double z = std::max(0.0, zpath.sample(f.tof[itof].t_s).x_m);
      tof_h = z + p.err_tof_bias_m + tof.normal(tof_sigma_m(z));
      tof_have = true;
      ++itof;
    }
    (void)h;
    return tof_have ? tof_h : 0.0;
  };

  // Take-off at the first IMU time after the rest whose height exceeds takeoff_m.
  const double t_rest = f.imu.front().t_s + b.rest_s;
  size_t i0 = 0, hh = 0;
  for (size_t i = 0; i < f.imu.size(); ++i) {
    if (f.imu[i].t_s <= t_rest) continue;
    if (height_at(f.imu[i].t_s, hh) > b.takeoff_m) {
      i0 = i;
      break;
    }
  }
  if (i0 == 0)
    throw InputError(f.dir, "real_takeoff_m", "no take-off found in the twin", "a flight that takes off (docs/real_flights.md)");
  in.takeoff_s = f.imu[i0].t_s;
  size_t th = 0;
  const PoseSample p0 = truth_at(f, in.takeoff_s, th);
  in.init_x_m = p0.p_m.x;
  in.init_y_m = p0.p_m.y;
  itof = 0;
  tof_have = reached = false;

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
  for (int64_t k = 1;; ++k) {
    const double t1 = in.takeoff_s + static_cast<double>(k) * T;
    if (t1 > f.imu.back().t_s) break;
    StepInput st;
    st.t_s = t1;
    st.dt_s = T;
    while (ii < f.imu.size() && f.imu[ii].t_s <= t1) {
      const TrajSample a = path.sample(f.imu[ii].t_s);
      accel.sample(a.ax_mps2, a.ay_mps2);
      ++st.imu_samples;
      ++ii;
    }
    if (st.imu_samples > 0) {
      const AccelReading m = accel.take_mean();
      st.ax_mps2 = m.ax_mps2;
      st.ay_mps2 = m.ay_mps2;
    } else if (!in.steps.empty()) {
      st.ax_mps2 = in.steps.back().ax_mps2;
      st.ay_mps2 = in.steps.back().ay_mps2;
    }
    Quat q;
    const Vec3 tag = tag_at(t1, th, &q);
    const Vec3 l = rotate(q, kTagLeverBody_m);
    const double hb = height_at(t1, th);
    st.tag_z_m = hb + l.z;
    st.lever_x_m = l.x;
    st.lever_y_m = l.y;
    st.truth_tag_x_m = tag.x;
    st.truth_tag_y_m = tag.y;
    st.truth_z_m = tag.z - l.z;
    st.truth_airborne = st.truth_z_m > kAirborneTruthZ_m;

    st.tdoa_begin = static_cast<uint32_t>(in.tdoa.size());
    for (; it < f.tdoa.size() && f.tdoa[it].t_s <= t1; ++it) {
      const TdoaSample& m = f.tdoa[it];
      const int a = f.anchor_index(m.id_a), bb = f.anchor_index(m.id_b);
      const Vec3 &pa = in.anchors[static_cast<size_t>(a)], &pb = in.anchors[static_cast<size_t>(bb)];
      size_t h2 = th;
      const Vec3 pt = tag_at(m.t_s, h2, nullptr);
      // The radios are where the anchors really are (survey error, errors=measured); the filter knows the survey.
      Vec3 ta = pa, tb = pb;
      if (s.errors) {
        const Point2 ea = s.errors->true_anchor(a), eb = s.errors->true_anchor(bb);
        ta = {ea.x_m, ea.y_m, pa.z};
        tb = {eb.x_m, eb.y_m, pb.z};
      }
      const double truth = tdoa_model_m(pt, ta, tb);
      // The simulator's law (tdoa_measurement.h): the channel's per placement when it has them.
      // Issue 19: the links in 3-D (the tag's height, the anchors' surveyed heights, obstacles.csv's prisms).
      double err = tdoa_link_error_3d_m(s, {pt.x, pt.y, pt.z}, {ta.x, ta.y, ta.z}, {tb.x, tb.y, tb.z}, 0, a, bb, chan, tdoa);
      if (s.errors) err += errors::tdoa_persistent_m(*s.errors, fields, a, bb, pt.x, pt.y);
      // The residual the scoring sees is against the surveyed anchors, as on the real flight.
      err += truth - tdoa_model_m(pt, pa, pb);
      const double d = tdoa_model_m(pt, pa, pb) + err;
      if (std::fabs(d) > norm3(pa.x - pb.x, pa.y - pb.y, pa.z - pb.z)) {
        ++in.tdoa_impossible;
        continue;
      }
      TdoaInput di;
      di.t_s = m.t_s;
      di.a = a;
      di.b = bb;
      di.d_m = d;
      di.truth_residual_m = err;
      di.truth_airborne = pt.z - rotate(truth_at(f, m.t_s, h2).q, kTagLeverBody_m).z > kAirborneTruthZ_m;
      in.tdoa.push_back(di);
    }
    st.tdoa_end = static_cast<uint32_t>(in.tdoa.size());

    st.flow_begin = static_cast<uint32_t>(in.flow.size());
    for (; ifl < f.flow.size() && f.flow[ifl].t_s <= t1; ++ifl) {
      FlowInput fi;
      fi.t_s = f.flow[ifl].t_s;
      fi.frame_s = fi.t_s - last_flow_t;
      last_flow_t = fi.t_s;
      size_t h3 = th;
      const PoseSample att = truth_at(f, fi.t_s, h3);
      fi.yaw_rad = yaw_of(att.q);
      fi.r22 = r22_of(att.q);
      fi.height_m = hb;
      // Counts of the true body velocity at the true height, the gyro term compensated exactly (flow.h).
      const TrajSample v = path.sample(fi.t_s - 0.5 * fi.frame_s);
      const double c = std::cos(fi.yaw_rad), sn = std::sin(fi.yaw_rad);
      const double z = std::max(0.08, zpath.sample(fi.t_s).x_m);
      const double g = p.real_flow_counts_per_rad * fi.frame_s * fi.r22 / z;
      fi.count_bx = std::nearbyint(g * (c * v.vx_mps + sn * v.vy_mps) + flow.normal(p.flow_sigma_counts));
      fi.count_by = std::nearbyint(g * (-sn * v.vx_mps + c * v.vy_mps) + flow.normal(p.flow_sigma_counts));
      if (b.flow) in.flow.push_back(fi);
    }
    st.flow_end = static_cast<uint32_t>(in.flow.size());
    in.steps.push_back(st);
  }
  in.tdoa_after_end = static_cast<int64_t>(f.tdoa.size() - it);
  if (in.steps.empty()) throw InputError(f.dir + "/imu.csv", "t_s", "no IMU sample after the take-off", "the flight's IMU until it lands");
  return in;
}

}  // namespace uwbsim::realflight
