// A recorded flight through the drone's own filter (--real-flight DIR --set estimator=crazyflie; issue 21
// item 4, docs/real_flights.md "The drone's own filter"): upstream crazyflie-firmware's 9-state Kalman
// filter in 3-D with its own attitude (src/estimators/crazyflie/recorded.h), fed what the drone's sensors
// task and decks enqueued — the logged IMU in g and deg/s, the raw TDOA with the surveyed 3-D anchors
// through mm_tdoa and its outlier filter, the ToF through mm_tof and the flow through mm_flow where the
// flight has them — and scored exactly as the agent's EKF (FlightScorer, estimate.h). The truth gives the
// initial position at take-off and the scores, nothing else.
#pragma once
#include <string>

#include "estimate.h"
#include "../estimators/crazyflie/recorded.h"

namespace uwbsim::realflight {

/// The log's accelerometer unit: util-flights.md, "logged in g, x9.81".
inline constexpr double kLogG_mps2 = 9.81;

/// Refuses what estimator=crazyflie cannot mean on a flight (InputError, exit 2): the twin (its inputs
/// are the 2-D EKF's, no body IMU) and a robust= mode (upstream has its own TDoA outlier filter).
void check_crazyflie(const Scenario& s, bool twin);

/// What the replay feeds the filter and drops, besides the tape.
struct CrazyflieTapeCounts {
  int64_t tof_dropped = 0, flow_dropped = 0;
  bool tof = false;
};

/// The tape of a recorded flight from its take-off (in.takeoff_s, the same rule as the EKF's) to its end:
/// start at the truth tag position at take-off, the IMU as logged (m/s^2 -> g, rad/s -> deg/s), in.tdoa
/// (impossible values already dropped) with the preferences' ekf_sigma_tdoa_m, the ToF (zranger2.c's
/// limit and noise model) unless real_height_m is set, the flow (flowdeck_v1v2.c's axes, outlier limit
/// and dt) when flow=on; the estimate read at each of in.steps.
crazyflie::RecordedTape crazyflie_tape(const Scenario& s, const Flight& f, const Inputs& in, CrazyflieTapeCounts& c);

/// Runs the tape and scores it like run_estimator. Throws RunDiverged on a non-finite estimate.
FlightResult run_crazyflie(const Scenario& s, const Flight& f, const Inputs& in, bool keep_log);

}  // namespace uwbsim::realflight
