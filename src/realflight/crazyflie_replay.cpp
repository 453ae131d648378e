#include "crazyflie_replay.h"

#include <chrono>
#include <cmath>

#include "../estimator/robust.h"
#include "../sensors/flow.h"
#include "uwbsim/error.h"

namespace uwbsim::realflight {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kZrangerOutlier_m = 5.0;  // zranger2.c: RANGE_OUTLIER_LIMIT 5000 mm
constexpr double kFlowOutlierCounts = 100;  // flowdeck_v1v2.c: OULIER_LIMIT

}  // namespace

void check_crazyflie(const Scenario& s, bool twin) {
  const Params& p = s.prefs;
  if (twin)
    throw InputError(p.where_of("estimator", "command line"), "estimator",
                     "'crazyflie' replays recorded flights only: the twin's inputs are the 2-D EKF's (a world-frame "
                     "acceleration, no body IMU)",
                     "--real-flight DIR with estimator=crazyflie, or --twin DIR with estimator=uwbsim");
  if (s.robust && s.robust->mode != RobustMode::kOff)
    throw InputError(p.where_of("robust", "command line"), "robust",
                     "estimator=crazyflie has upstream's own TDoA outlier filter, not robust=" + p.robust,
                     "robust=off with estimator=crazyflie (conf/real_flights.xml sets huber: add --set robust=off)");
}

crazyflie::RecordedTape crazyflie_tape(const Scenario& s, const Flight& f, const Inputs& in, CrazyflieTapeCounts& c) {
  const Params& p = s.prefs;
  crazyflie::RecordedTape t;
  t.start_s = in.takeoff_s;
  // The filter's position is the antenna's (upstream's models have no lever arm): start at the truth tag.
  size_t h = 0;
  const PoseSample p0 = truth_at(f, in.takeoff_s, h);
  const Vec3 l0 = rotate(p0.q, kTagLeverBody_m);
  t.x_m = p0.p_m.x + l0.x;
  t.y_m = p0.p_m.y + l0.y;
  t.z_m = p0.p_m.z + l0.z;
  t.sigma_xy_m = p.ekf_init_sigma_pos_m;
  t.sigma_v_mps = p.ekf_init_sigma_vel_mps;
  t.general_purpose = p.real_cf_build == "general_purpose";
  // The IMU as the sensors task enqueued it: the log's values (its rest bias already removed on board).
  for (const ImuSample& m : f.imu)
    if (m.t_s > in.takeoff_s)
      t.imu.push_back({m.t_s,
                       {m.acc_mps2.x / kLogG_mps2, m.acc_mps2.y / kLogG_mps2, m.acc_mps2.z / kLogG_mps2},
                       {m.gyro_radps.x * kRadToDeg, m.gyro_radps.y * kRadToDeg, m.gyro_radps.z * kRadToDeg}});
  // TDOA: anchor 0 = A, anchor 1 = B, distanceDiff = |p - a_B| - |p - a_A| (util-flights.md, mm_tdoa.c).
  for (const TdoaInput& d : in.tdoa) {
    const Vec3& a = in.anchors[static_cast<size_t>(d.a)];
    const Vec3& b = in.anchors[static_cast<size_t>(d.b)];
    t.tdoa.push_back({d.t_s, {a.x, a.y, a.z}, {b.x, b.y, b.z}, in.anchor_ids[static_cast<size_t>(d.a)],
                      in.anchor_ids[static_cast<size_t>(d.b)], d.d_m, p.ekf_sigma_tdoa_m});
  }
  const double t_end = in.steps.back().t_s;
  // ToF: real_height_m replaces the ToF (as for the EKF); zranger2.c enqueues every range below 5 m.
  c.tof = f.has_tof && !(p.real_height_m > 0);
  if (c.tof)
    for (const TofSample& m : f.tof) {
      if (m.t_s <= in.takeoff_s || m.t_s > t_end) continue;
      if (!(m.range_m < kZrangerOutlier_m)) {
        ++c.tof_dropped;
        continue;
      }
      t.tof.push_back({m.t_s, m.range_m, tof_sigma_m(m.range_m)});
    }
  // Flow: body-x counts = -dpixel_y, body-y = -dpixel_x; an outlier frame is dropped and does not restart
  // dt; a frame without motion (both counts 0: the log has no motion bit) restarts dt and is not enqueued.
  if (p.flow == "on") {
    double last = -1;
    for (const FlowSample& m : f.flow) {
      if (m.t_s > t_end) break;
      const double bx = -m.dpixel_y, by = -m.dpixel_x;
      const bool after = m.t_s > in.takeoff_s;
      if (!(std::fabs(bx) < kFlowOutlierCounts && std::fabs(by) < kFlowOutlierCounts)) {
        c.flow_dropped += after;
        continue;
      }
      const double dt = last < 0 ? 0.0 : m.t_s - last;
      last = m.t_s;
      if (!after) continue;
      if ((bx == 0 && by == 0) || !(dt > 0)) {
        ++c.flow_dropped;
        continue;
      }
      t.flow.push_back({m.t_s, bx, by, p.ekf_flow_sigma_counts, dt});
    }
  }
  t.sample_t_s.reserve(in.steps.size());
  for (const StepInput& st : in.steps) t.sample_t_s.push_back(st.t_s);
  return t;
}

FlightResult run_crazyflie(const Scenario& s, const Flight& f, const Inputs& in, bool keep_log) {
  const auto wall0 = std::chrono::steady_clock::now();
  check_crazyflie(s, in.source != "real");
  FlightResult r;
  FlightScorer score(in, keep_log, r);
  r.estimator = "crazyflie";
  CrazyflieTapeCounts c;
  const crazyflie::RecordedTape tape = crazyflie_tape(s, f, in, c);
  const crazyflie::RecordedRun run = crazyflie::replay_recorded(tape);
  r.height_source = c.tof ? "tof (mm_tof)"
                          : "none: the filter's own z (real_height_m only finds the take-off)";
  for (size_t k = 0; k < in.steps.size(); ++k) {
    const crazyflie::RecordedSample& e = run.samples[k];
    score.step(in.steps[k], {0, 0, 0, 0, e.x_m, e.y_m, e.pxx_m2, e.pxy_m2, e.pyy_m2, e.vx_mps, e.vy_mps, 0, 0, e.z_m, 0});
  }
  score.finish();
  for (uint8_t a : run.tdoa_applied) ++(a ? r.tdoa_applied : r.tdoa_rejected);
  r.tof_applied = run.tof_applied;
  r.flow_applied = run.flow_applied;
  r.flow_rejected = static_cast<int64_t>(tape.flow.size()) - run.flow_applied;
  r.flow_dropped = c.flow_dropped;
  r.tof_dropped = c.tof_dropped;
  r.filter_resets = run.resets;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

}  // namespace uwbsim::realflight
