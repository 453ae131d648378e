// C++ owner of one agent's upstream filter (cf_core.h) and the one lock that serialises calls into
// upstream (its scratch matrices are function-static; every call writes the scratch entries it
// reads, so the results do not depend on the order in which agents take the lock).
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <mutex>

#include "cf_core.h"

namespace uwbsim::crazyflie {

/// Held for a whole step of one filter by whoever calls into upstream.
std::mutex& upstream_lock();

struct ImuSample {
  Axis3f acc_g;     // accelerometer, g
  Axis3f gyro_dps;  // gyroscope, deg/s
};

struct CfState {
  std::array<float, 9> S;   // x y z (world), px py pz (body velocity), d0 d1 d2
  std::array<float, 81> P;  // row-major
  std::array<float, 4> q;
  std::array<float, 9> R;   // body to world, row-major
};

class CfFilter {
 public:
  CfFilter() : a_(cf_agent_new(), &cf_agent_free) {
    if (!a_) throw std::bad_alloc();
  }
  void init(float x_m, float y_m, float z_m, float vx_mps, float vy_mps, float sigma_xy_m, float sigma_v_mps,
            uint32_t now_ms) {
    cf_agent_init(a_.get(), x_m, y_m, z_m, vx_mps, vy_mps, sigma_xy_m, sigma_v_mps, now_ms);
  }
  void general_purpose() { cf_agent_general_purpose(a_.get()); }
  void imu(const ImuSample& s) { cf_agent_imu(a_.get(), &s.acc_g, &s.gyro_dps); }
  void loop_begin(uint32_t now_ms) { cf_agent_loop_begin(a_.get(), now_ms); }
  void loop_end(uint32_t now_ms) { cf_agent_loop_end(a_.get(), now_ms); }
  bool tdoa(const tdoaMeasurement_t& m, uint32_t now_ms) { return cf_agent_tdoa(a_.get(), &m, now_ms) != 0; }
  void distance(const distanceMeasurement_t& m) { cf_agent_distance(a_.get(), &m); }
  void distance_relative(const distanceMeasurement_t& m) { cf_agent_distance_relative(a_.get(), &m); }
  void state_scalar(const float h[9], float error, float std_dev) { cf_agent_state_scalar(a_.get(), h, error, std_dev); }
  void distance_scaled(const distanceMeasurement_t& m, float cov_scale) {
    cf_agent_distance_scaled(a_.get(), &m, cov_scale);
  }
  void tof(const tofMeasurement_t& m) { cf_agent_tof(a_.get(), &m); }
  void flow(const flowMeasurement_t& m) { cf_agent_flow(a_.get(), &m); }

  CfState state() const {
    CfState s;
    cf_agent_state(a_.get(), s.S.data(), s.P.data(), s.q.data(), s.R.data());
    return s;
  }
  int64_t resets() const { return cf_agent_resets(a_.get()); }

 private:
  std::unique_ptr<cf_agent_t, void (*)(cf_agent_t*)> a_;
};

/// World-frame horizontal velocity R * body velocity.
inline void world_velocity(const CfState& s, double& vx, double& vy) {
  vx = s.R[0] * s.S[3] + s.R[1] * s.S[4] + s.R[2] * s.S[5];
  vy = s.R[3] * s.S[3] + s.R[4] * s.S[4] + s.R[5] * s.S[5];
}

}  // namespace uwbsim::crazyflie
