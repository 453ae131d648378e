// A recorded flight through the drone's own filter (estimator=crazyflie on --real-flight, issue 21
// item 4; docs/real_flights.md "The drone's own filter"): what the sensors task and the decks enqueued,
// in the drone's units, replayed through upstream's estimator task loop (cf_core.h) millisecond by
// millisecond. Plain types only, so src/realflight/ builds the tape without upstream's headers.
#pragma once
#include <cstdint>
#include <vector>

namespace uwbsim::crazyflie {

/// One IMU sample as the sensors task enqueues it: body frame (x forward, y left, z up).
struct RecordedImu {
  double t_s;
  double acc_g[3];     // specific force, g
  double gyro_dps[3];  // body rates, deg/s (the sensors task's bias already removed)
};
/// tdoaMeasurement_t: distance_diff_m = |p - anchor1| - |p - anchor0| (mm_tdoa.c).
struct RecordedTdoa {
  double t_s;
  double anchor0_m[3], anchor1_m[3];
  int id0, id1;
  double distance_diff_m, std_dev_m;
};
/// tofMeasurement_t (zranger2.c): the range along the body z axis.
struct RecordedTof {
  double t_s, distance_m, std_dev_m;
};
/// flowMeasurement_t (flowdeck_v1v2.c): counts of body-x and body-y motion over dt.
struct RecordedFlow {
  double t_s, dpixelx, dpixely, std_dev, dt_s;
};

struct RecordedTape {
  // estimatorKalmanInit at start_s with kalman.initialX/Y/Z = the start position (level, yaw 0, at rest).
  double start_s = 0, x_m = 0, y_m = 0, z_m = 0, sigma_xy_m = 0, sigma_v_mps = 0;
  // The firmware as built for a quadrotor (false: quadIsFlying in the air, thrust along body z only) or with
  // CONFIG_ESTIMATOR_KALMAN_GENERAL_PURPOSE (true: a tracker; the whole accelerometer, attitude reversion).
  bool general_purpose = false;
  // Each stream in time order, all after start_s, on the log's clock.
  std::vector<RecordedImu> imu;
  std::vector<RecordedTdoa> tdoa;
  std::vector<RecordedTof> tof;
  std::vector<RecordedFlow> flow;
  std::vector<double> sample_t_s;  // when to read the estimate, ascending
};

/// The filter's state when read: position (world), world velocity R v_b, the xy covariance.
struct RecordedSample {
  double x_m, y_m, z_m, vx_mps, vy_mps, pxx_m2, pxy_m2, pyy_m2;
};

struct RecordedRun {
  std::vector<RecordedSample> samples;  // one per sample_t_s
  std::vector<uint8_t> tdoa_applied;    // per tape TDOA: 1 if the filter took it, 0 if the outlier filter refused it
  int64_t tof_applied = 0, flow_applied = 0, resets = 0;
};

/// Runs the tape: at each millisecond k after start_s, the loop of estimator_kalman.c's kalmanTask
/// (prediction every 10 ms on the sub-sampled IMU, process noise, the queued measurements that arrived
/// in (k - 1, k] ms in arrival order, finalisation, the supervisor); the estimate read at t is the
/// state after the loop of floor(t) ms. Deterministic (holds upstream_lock()). Without the fixture:
/// an InputError naming it.
RecordedRun replay_recorded(const RecordedTape& tape);

}  // namespace uwbsim::crazyflie
