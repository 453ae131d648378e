// The estimator's inputs of one flight (issue 19, docs/real_flights.md): what the 2-D agent EKF consumes,
// step by step, built either from a recorded flight (from_flight: IMU through the Mahony attitude to a
// world-frame acceleration, the height from ToF or the commanded height, the raw TDOA with its sign, the
// lever arm) or from its digital twin (twin.h: the same schedule simulated with the preferences' errors).
// The truth rides along only for scoring (truth_* fields, never read by the filter) and for the initial
// position at take-off.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "flight.h"
#include "uwbsim/params.h"

namespace uwbsim::realflight {

/// UTIL's tag lever arm in the body frame (util-flights.md; the UTIL scripts' value).
inline constexpr Vec3 kTagLeverBody_m{-0.01245, 0.00127, 0.0908};
/// Airborne for scoring: the truth body height above this (util-flights.md's residual statistics).
inline constexpr double kAirborneTruthZ_m = 0.3;

/// One TDOA the filter gets: anchors A, B (indices into Inputs::anchors) and d = |p - a_B| - |p - a_A|.
struct TdoaInput {
  double t_s = 0;
  int a = 0, b = 0;
  double d_m = 0;
  // Scoring only: the residual against the truth tag position, and whether the truth says airborne.
  double truth_residual_m = 0;
  bool truth_airborne = false;
};

/// One flow frame in body axes (counts of body-x and body-y motion) with what its model needs.
struct FlowInput {
  double t_s = 0, frame_s = 0;
  double count_bx = 0, count_by = 0;  // body-x motion = -dpixel_y, body-y = -dpixel_x (flowdeck_v1v2.c)
  double gyro_x_radps = 0, gyro_y_radps = 0;  // mean body rates over the frame
  double yaw_rad = 0, r22 = 1, height_m = 0;  // attitude and body height the drone estimates
};

/// One EKF step: the prediction over (t - dt, t] and the measurements that arrived in it.
struct StepInput {
  double t_s = 0, dt_s = 0;
  double ax_mps2 = 0, ay_mps2 = 0;  // mean world-frame acceleration, gravity removed
  int imu_samples = 0;
  double tag_z_m = 0;                    // the tag's height the filter assumes
  double lever_x_m = 0, lever_y_m = 0;   // horizontal part of R l (tag = body + lever)
  uint32_t tdoa_begin = 0, tdoa_end = 0;  // into Inputs::tdoa
  uint32_t flow_begin = 0, flow_end = 0;  // into Inputs::flow
  // Scoring only (truth):
  double truth_tag_x_m = 0, truth_tag_y_m = 0, truth_z_m = 0;
  bool truth_airborne = false;
};

struct Inputs {
  std::string flight;   // folder name
  std::string source;   // "real" or "twin"
  std::vector<Vec3> anchors;  // surveyed 3-D positions, in Flight::anchors order
  std::vector<int> anchor_ids;
  double takeoff_s = 0;
  double init_x_m = 0, init_y_m = 0;  // truth body position at take-off (the one use of truth besides scoring)
  std::vector<StepInput> steps;
  std::vector<TdoaInput> tdoa;
  std::vector<FlowInput> flow;
  std::string height_source;  // "tof" or "commanded H m"
  // Counted, never silently dropped:
  int64_t tdoa_rows = 0, tdoa_before_takeoff = 0, tdoa_impossible = 0, tdoa_after_end = 0;
  int64_t tof_invalid = 0, flow_rows = 0, flow_before_takeoff = 0;
};

/// Settings of the input builder, from the preferences (real_*).
struct BuildSettings {
  int ekf_hz = 100;
  double height_m = 0;     // 0: the height from the ToF; > 0: the commanded flight height
  double takeoff_m = 0.2;  // take-off when the height source first exceeds this
  double rest_s = 1.0;     // the drone rests for this long at the log's start (gyro bias, gravity)
  bool flow = false;
};
BuildSettings build_settings(const Params& p);

/// The inputs of a recorded flight. Throws InputError when the flight cannot give them (no take-off,
/// no ToF and no commanded height, flow asked of a flight without flow.csv).
Inputs from_flight(const Flight& f, const BuildSettings& b, const std::string& where);

/// |(dx, dy, dz)|.
double norm3(double dx, double dy, double dz);

/// The TDOA of util-flights.md at a tag position: |p - a_B| - |p - a_A|.
double tdoa_model_m(const Vec3& p_tag, const Vec3& a_A, const Vec3& a_B);

}  // namespace uwbsim::realflight
