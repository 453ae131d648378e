// estimator=crazyflie (issue 21, SPEC 4.1): one agent's Crazyflie estimator, upstream's Kalman
// filter (cf_core.h) fed what the drone senses of the 2-D world (lift.h) at each EKF tick, and the
// firmware's scheme step (firmware/src/twr/uwb_range_step.c) for peer ranges, as deck B calls it.
//
// At each EKF tick t the drone's estimator task has run once per millisecond since the last tick
// (1 kHz, as the stabiliser releases it on the drone): process noise each millisecond, a
// prediction every 10 ms on the IMU sub-samples, the queued measurements at t, finalisation.
// The IMU reaches the sub-samplers once per EKF tick (its mean over the tick).
#pragma once
#include <cstdint>
#include <vector>

#include "cf_filter.h"
#include "uwbsim/ekf.h"
#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"
#include "../../radio/tdoa_measurement.h"
#include "../../radio/twr_measurement.h"
#include "../../sensors/accelerometer.h"
#include "../../sensors/flow.h"

namespace uwbsim::crazyflie {

/// What one EKF tick brings (the sense stage's record, with the vehicle's tilt for the lifting).
struct CfTick {
  int64_t tick = 0;
  AccelReading acc;          // world-frame horizontal accelerometer mean (truth, noise, bias) over the tick
  double roll_rad = 0, pitch_rad = 0;  // the vehicle's tilt now
  const TdoaPair* tdoa = nullptr;      // the TDOA pair due now, if any
  const std::vector<TwrDelivery>* twr = nullptr;
  const FlowReading* flow = nullptr;   // a Flowdeck frame waiting, if any (flow = on)
  bool tof_valid = false;              // flow = on: the Flowdeck's latest ToF height
  double tof_height_m = 0;
  bool tof_new = false;                // ... read since the last tick
};

class CrazyflieEstimator {
 public:
  /// Starts at the agent's initial estimate (position, velocity) with its standard deviations,
  /// at the held height, level.
  void init(const Scenario& s, int id, double x_m, double y_m, double vx_mps, double vy_mps);
  /// One EKF tick; counts into `c` what was applied, refused or skipped, one event per TDOA/TWR
  /// input into `events` when given; returns the peer of the latest applied range, or -1.
  int step(const Scenario& s, const CfTick& in, AgentResult& c, std::vector<MeasurementEvent>* events = nullptr);

  /// The view other readers of an EKF take (controller, publication, metrics): position, world
  /// velocity, zero bias; the covariance's position and velocity blocks (velocity rotated to the world).
  void view(Ekf::Vec& x, Ekf::Mat& P) const;
  int64_t resets() const { return f_.resets(); }

 private:
  CfFilter f_;
  int id_ = 0;
  uint32_t last_ms_ = 0;
  double roll_prev_ = 0, pitch_prev_ = 0;
  double wx_ = 0, wy_ = 0;  // latest body rates (rad/s), for the flow's rotation term
  Rng tof_rng_;             // flow = off: the drone's ToF is still there (the Flowdeck's VL53L1x)
  CfState st_{};
};

/// Checks that the scenario can run with estimator=crazyflie; throws InputError naming the key.
void validate(const Scenario& s);

}  // namespace uwbsim::crazyflie
