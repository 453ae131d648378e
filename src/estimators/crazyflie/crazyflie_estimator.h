// estimator=crazyflie (issue 21, SPEC 4.1): one agent's Crazyflie estimator, upstream's Kalman
// filter (cf_core.h) fed what the drone senses of the 2-D world (lift.h) at each EKF tick, and the
// firmware's scheme step (firmware/src/twr/uwb_range_step.c) for peer ranges, as deck B calls it;
// scheme=pairwise through the drone's side of the scheme (firmware/src/twr/uwb_pw_link.c, the
// functions deck B's radio engine calls at the exchange's frames) with deck B's hooks: the estimate
// read from the latest filter iteration, each own half into the estimator's queue (upstream's
// length), applied by the next loop as the patched updateQueuedMeasurements applies it.
//
// At each EKF tick t the drone's estimator task has run once per millisecond since the last tick
// (1 kHz, as the stabiliser releases it on the drone): process noise each millisecond, a
// prediction every 10 ms on the IMU sub-samples, the queued measurements at t, finalisation.
// The IMU reaches the sub-samplers once per EKF tick (its mean over the tick).
#pragma once
#include <cstdint>
#include <memory>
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
#include "../estimator.h"
#include "uwb_pw_link.h"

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

  // scheme=pairwise (the estimator seam's hooks, estimator.h): requester at the request tick,
  // responder in the serial stage after the epoch, requester when its exchange got no Report.
  bool begin_request(TwrRequest& req);
  TwrRefusal respond(const Scenario& s, const TwrRequest& r, TwrRefusal why, TwrDelivery& d, AgentResult& c,
                     NoReply& requester_aborts);
  void no_reply(NoReply how);
  /// The drone's pairwise link (tests, diagnostics); null unless scheme=pairwise.
  const uwb_pw_link_t* pairwise_link() const { return pw_.get(); }

  /// Upstream's measurement queue length (estimator.c, MEASUREMENTS_QUEUE_SIZE).
  static constexpr size_t kQueueLength = 20;

 private:
  static bool get_estimate(void* ctx, uwb_pos_estimate_t* est, float* z_m);
  static bool enqueue_pairwise(void* ctx, const distanceMeasurement_t* rel, const distanceMeasurement_t* abs);
  static bool get_kalman(void* ctx, uwb_pw_kalman_t* k);
  static bool enqueue_state_scalar(void* ctx, const float h[UWB_PW_KF_N], float error, float std_dev);
  bool queue_full() const { return queue_.size() >= kQueueLength; }
  void apply_queue();
  int finish(const Scenario& s, const TwrDelivery& d, int64_t tick, AgentResult& c,
             std::vector<MeasurementEvent>* events);

  CfFilter f_;
  int id_ = 0;
  uint32_t last_ms_ = 0;
  double roll_prev_ = 0, pitch_prev_ = 0;
  double wx_ = 0, wy_ = 0;  // latest body rates (rad/s), for the flow's rotation term
  Rng tof_rng_;             // flow = off: the drone's ToF is still there (the Flowdeck's VL53L1x)
  CfState st_{};
  uint32_t st_ms_ = 0;  // the time of st_ (the latest filter iteration): the link's clock
  std::unique_ptr<uwb_pw_link_t> pw_;          // its peers pointer points into itself: never moved
  struct Queued {  // one own half waiting for the next filter loop (upstream's measurement_t)
    bool scalar;    // MeasurementTypeStateScalar, else MeasurementTypeDistanceRelative
    distanceMeasurement_t dist;
    float h[UWB_PW_KF_N], error, std_dev;
  };
  std::vector<Queued> queue_;
  uwb_peer_twr_ops_t ops_{};
  double sigma_twr_m_ = 0;
  uint8_t seq_ = 0;
};

/// Checks that the scenario can run with estimator=crazyflie; throws InputError naming the key.
void validate(const Scenario& s);

}  // namespace uwbsim::crazyflie
