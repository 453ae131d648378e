#include "recorded.h"

#include <cmath>
#include <cstring>

#include "uwbsim/error.h"

#ifdef UWBSIM_HAVE_CRAZYFLIE
#include <mutex>

#include "cf_filter.h"
#endif

namespace uwbsim::crazyflie {

#ifdef UWBSIM_HAVE_CRAZYFLIE
namespace {

// The kalmanTask loop that dequeues a sample stamped t: the first millisecond k with t <= k.
uint32_t loop_of(double t_s) { return static_cast<uint32_t>(std::ceil(t_s * 1000.0)); }

bool p_changed(const CfState& a, const CfState& b) { return std::memcmp(a.P.data(), b.P.data(), sizeof(float) * 81) != 0; }

}  // namespace

RecordedRun replay_recorded(const RecordedTape& tape) {
  RecordedRun out;
  out.tdoa_applied.assign(tape.tdoa.size(), 0);
  out.samples.reserve(tape.sample_t_s.size());
  CfFilter f;
  const uint32_t ms0 = static_cast<uint32_t>(std::floor(tape.start_s * 1000.0));
  std::lock_guard<std::mutex> lock(upstream_lock());
  f.init(static_cast<float>(tape.x_m), static_cast<float>(tape.y_m), static_cast<float>(tape.z_m), 0.0f, 0.0f,
         static_cast<float>(tape.sigma_xy_m), static_cast<float>(tape.sigma_v_mps), ms0);
  if (tape.general_purpose) f.general_purpose();
  size_t ii = 0, it = 0, io = 0, ifl = 0, is = 0;
  const size_t ns = tape.sample_t_s.size();
  for (uint32_t ms = ms0 + 1; is < ns; ++ms) {
    f.loop_begin(ms);
    // The queue in arrival order: the earliest of the four streams' heads first (ties: IMU, TDOA, ToF, flow).
    for (;;) {
      double t = INFINITY;
      int kind = -1;
      if (ii < tape.imu.size() && loop_of(tape.imu[ii].t_s) <= ms) t = tape.imu[ii].t_s, kind = 0;
      if (it < tape.tdoa.size() && loop_of(tape.tdoa[it].t_s) <= ms && tape.tdoa[it].t_s < t) t = tape.tdoa[it].t_s, kind = 1;
      if (io < tape.tof.size() && loop_of(tape.tof[io].t_s) <= ms && tape.tof[io].t_s < t) t = tape.tof[io].t_s, kind = 2;
      if (ifl < tape.flow.size() && loop_of(tape.flow[ifl].t_s) <= ms && tape.flow[ifl].t_s < t) kind = 3;
      if (kind < 0) break;
      if (kind == 0) {
        const RecordedImu& m = tape.imu[ii++];
        ImuSample s;
        s.acc_g = {static_cast<float>(m.acc_g[0]), static_cast<float>(m.acc_g[1]), static_cast<float>(m.acc_g[2])};
        s.gyro_dps = {static_cast<float>(m.gyro_dps[0]), static_cast<float>(m.gyro_dps[1]), static_cast<float>(m.gyro_dps[2])};
        f.imu(s);
      } else if (kind == 1) {
        const RecordedTdoa& m = tape.tdoa[it];
        tdoaMeasurement_t d{};
        d.anchorPositions[0].x = static_cast<float>(m.anchor0_m[0]);
        d.anchorPositions[0].y = static_cast<float>(m.anchor0_m[1]);
        d.anchorPositions[0].z = static_cast<float>(m.anchor0_m[2]);
        d.anchorPositions[1].x = static_cast<float>(m.anchor1_m[0]);
        d.anchorPositions[1].y = static_cast<float>(m.anchor1_m[1]);
        d.anchorPositions[1].z = static_cast<float>(m.anchor1_m[2]);
        d.anchorIds[0] = static_cast<uint8_t>(m.id0);
        d.anchorIds[1] = static_cast<uint8_t>(m.id1);
        d.distanceDiff = static_cast<float>(m.distance_diff_m);
        d.stdDev = static_cast<float>(m.std_dev_m);
        out.tdoa_applied[it++] = f.tdoa(d, ms) ? 1 : 0;
      } else if (kind == 2) {
        const RecordedTof& m = tape.tof[io++];
        tofMeasurement_t d{};
        d.distance = static_cast<float>(m.distance_m);
        d.stdDev = static_cast<float>(m.std_dev_m);
        const CfState before = f.state();
        f.tof(d);  // mm_tof.c skips a reading when the body is tilted past 84 deg
        out.tof_applied += p_changed(before, f.state());
      } else {
        const RecordedFlow& m = tape.flow[ifl++];
        flowMeasurement_t d{};
        d.dpixelx = static_cast<float>(m.dpixelx);
        d.dpixely = static_cast<float>(m.dpixely);
        d.stdDevX = d.stdDevY = static_cast<float>(m.std_dev);
        d.dt = static_cast<float>(m.dt_s);
        const CfState before = f.state();
        f.flow(d);
        out.flow_applied += p_changed(before, f.state());
      }
    }
    f.loop_end(ms);
    // The estimate at t is the state after the loop of floor(t) ms (the latest the drone has at t).
    if (is < ns && static_cast<uint32_t>(std::floor(tape.sample_t_s[is] * 1000.0)) <= ms) {
      const CfState st = f.state();
      double vx, vy;
      world_velocity(st, vx, vy);
      const RecordedSample s{st.S[0], st.S[1], st.S[2], vx, vy, st.P[0], st.P[1], st.P[10]};
      while (is < ns && static_cast<uint32_t>(std::floor(tape.sample_t_s[is] * 1000.0)) <= ms) {
        out.samples.push_back(s);
        ++is;
      }
    }
  }
  out.resets = f.resets();
  return out;
}

#else

RecordedRun replay_recorded(const RecordedTape&) {
  throw InputError("estimator=crazyflie", "estimator", "built without the crazyflie-firmware fixture",
                   "../shared/fixtures/crazyflie-firmware-2a18fc29-min.tar.gz at configure time (UWBSIM_CF_FIXTURE)");
}

#endif

}  // namespace uwbsim::crazyflie
