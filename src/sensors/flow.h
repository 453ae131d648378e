// Flowdeck v2 generator: PMW3901 optical flow and VL53L1x time-of-flight height
// (issue 15; derivation and sources in docs/flown_tests.md, "The flow model").
//
// The simulator is 2-D: z is held at a flight height and psi = 0, so the body
// frame is the world frame up to the small tilt. Over one flow frame of T
// seconds the sensor accumulates motion counts
//     n_x = C (N / theta) * dx / z + w,   w ~ N(0, sigma_counts^2), rounded to an integer count,
// with dx the true horizontal displacement over the frame (T times the mean
// velocity), z the height, N = 35 pixels, theta = 2 sin(42 deg / 2) the ground
// length one aperture spans at unit height and C = 10 counts per pixel (so
// ~488 counts per radian of flow). Neglected: the rotation term
// (the firmware subtracts the gyro rate; we assume it does so exactly), the
// tilt factor cos(phi) cos(theta) (< 6 % at the 20 deg tilt limit, < 1 % in
// the scenarios' cruise) and the lever arm of the sensor.
#pragma once
#include <cstdint>

#include "uwbsim/rng.h"
#include "uwbsim/scenario.h"

namespace uwbsim {

namespace flowdeck {
// PMW3901: 35 x 35 pixel array with a 42 deg field of view (PMW3901MB-TXQT data
// sheet; upstream crazyflie-firmware mm_flow.c uses Npix = 35 and 2 sin(21 deg)).
inline constexpr double kPixels = 35.0;
inline constexpr double kThetaPix = 0.716736;  // 2 sin(21 deg): ground length of the aperture at unit height
// Counts per pixel at the default resolution register (0x26): upstream mm_flow.c scales counts by
// 3.8 / 0x26 = 0.1 to pixels. The same scale, ~488 counts/rad, matches PX4's PMW3901 driver (500 counts/rad,
// found experimentally) and upstream's older model (35 pixels over "4.2 deg": 477 counts/rad).
inline constexpr double kCountsPerPixel = 10.0;
// PMW3901 data sheet: working range 80 mm to infinity, maximum flow rate 7.4 rad/s.
inline constexpr double kMinHeight_m = 0.08;
inline constexpr double kMaxRate_radps = 7.4;
// Upstream flowdeck driver: a frame with |count| >= 100 on either axis is an outlier and is not used.
inline constexpr int kOutlierCounts = 100;
// VL53L1x data sheet: up to 4 m in long-distance mode; upstream's driver discards readings >= 5 m.
inline constexpr double kTofMaxRange_m = 4.0;
// Upstream zranger2.c noise model: sigma(z) = a (1 + exp(k (z - zA))), a = 2.5 mm at zA = 2.5 m and
// sigma = 0.2 m at zB = 4 m, which fixes k = ln(0.2 / 0.0025) / (4 - 2.5).
inline constexpr double kTofSigmaA_m = 0.0025;
inline constexpr double kTofPointA_m = 2.5;
inline constexpr double kTofSigmaB_m = 0.2;
inline constexpr double kTofPointB_m = 4.0;
}  // namespace flowdeck

/// Motion counts per metre of horizontal displacement at height z: C N / (theta z).
double flow_counts_per_m(double height_m);
/// Standard deviation of one VL53L1x reading at height z (upstream's exponential model).
double tof_sigma_m(double height_m);

/// Why a flow frame gave no measurement (each counted by the agent).
enum class FlowDrop {
  kNone = 0,
  kTooLow,    // below the PMW3901's 80 mm working range
  kTooFast,   // flow rate above the PMW3901's 7.4 rad/s
  kOutlier,   // |count| >= 100 (the driver's outlier limit)
  kNoMotion,  // both counts 0: the sensor's motion bit is clear and the driver pushes nothing
};

/// One PMW3901 frame: integer counts accumulated over frame_s.
struct FlowReading {
  int count_x = 0, count_y = 0;
  double frame_s = 0;
  FlowDrop drop = FlowDrop::kNone;
  bool valid() const { return drop == FlowDrop::kNone; }
};

/// One VL53L1x reading of the height.
struct TofReading {
  double height_m = 0;
  bool valid = false;  // false beyond the 4 m range
};

/// Immutable generator settings (from the preferences).
struct FlowDeckParams {
  double sigma_counts = 2.0;    // white noise on each axis' counts per frame, before rounding (upstream's default std)
  int flow_ticks = 10;      // sim ticks per flow frame (100 Hz at 1 kHz)
  int tof_ticks = 100;      // sim ticks per ToF reading (10 Hz at 1 kHz)
  double tick_s = 0.001;    // one sim tick
  // Errors that persist (issue 20), this deck's own draws: the counts are made from
  // scale * dx + z (gyro_bias * T + gyro_scale * (rotation over the frame)), the ToF reads z + tof_bias.
  bool errors = false;
  double scale = 1.0;
  double gyro_bias_x_radps = 0, gyro_bias_y_radps = 0, gyro_scale = 0;
  double tof_bias_m = 0;
};

/// One flow frame from the true displacement (dx, dy) over frame_s at height z.
FlowReading flow_frame(const FlowDeckParams& p, double dx_m, double dy_m, double height_m, double frame_s, Rng& rng);
/// One ToF reading of the true height z.
TofReading tof_read(double height_m, Rng& rng);

/// The deck on one agent: mutable state advanced once per sim tick after the dynamics.
class FlowDeck {
 public:
  FlowDeck() = default;
  FlowDeck(const FlowDeckParams& p, Rng flow_rng, Rng tof_rng) : p_(p), flow_rng_(flow_rng), tof_rng_(tof_rng) {}
  /// Agent `id`'s deck: the scenario's rates and noise, streams (seed, id, kFlowNoise / kTofNoise).
  FlowDeck(const Scenario& s, uint64_t id);
  /// Starts the first frame at the true position (x, y).
  void reset(double x_m, double y_m) {
    x0_m_ = x_m;
    y0_m_ = y_m;
  }
  /// After the dynamics of tick t (the state is the one at the end of the tick, time (t + 1) tick_s):
  /// ends a flow frame / takes a ToF reading when one is due. Returns which ones are new.
  struct Output {
    bool flow = false, tof = false;
  };
  Output step(int64_t t, double x_m, double y_m, double height_m, double roll_rad = 0, double pitch_rad = 0);
  const FlowReading& flow() const { return flow_; }
  const TofReading& tof() const { return tof_; }

 private:
  FlowDeckParams p_;
  Rng flow_rng_, tof_rng_;
  double x0_m_ = 0, y0_m_ = 0;
  double roll0_rad_ = 0, pitch0_rad_ = 0;  // the attitude at the frame's start (issue 20: gyro compensation)
  FlowReading flow_;
  TofReading tof_;
};

}  // namespace uwbsim
