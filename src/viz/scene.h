// What the animation shows, independent of OpenGL: the scene (anchors, zone, agents,
// trails, active TWR links, time) and the viewport that maps metres to pixels.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "uwbsim/params.h"
#include "uwbsim/scenario.h"
#include "uwbsim/sim.h"

namespace uwbsim::viz {

struct Rgb {
  uint8_t r, g, b;
  bool operator==(const Rgb&) const = default;
};

// Exact colours (no blending, no anti-aliasing), so that tests can find things by colour.
constexpr Rgb kBackground{255, 255, 255};
constexpr Rgb kZoneFill{232, 232, 232};
constexpr Rgb kZoneBorder{150, 150, 150};
constexpr Rgb kAnchor{20, 20, 20};
constexpr Rgb kAnchorDisabled{190, 190, 190};
constexpr Rgb kLink{110, 110, 110};
constexpr Rgb kLinkNlos{255, 0, 0};          // a TWR link through an obstacle (SPEC 3.6)
constexpr Rgb kObstacleFill{225, 205, 170};  // obstacles of the UWB channel
constexpr Rgb kObstacleBorder{140, 105, 60};
constexpr Rgb kText{0, 0, 0};
/// Agent k's colour (cycles after 8).
Rgb agent_color(int k);
/// The colour of agent k's flown path (its colour, lightened).
Rgb trail_color(int k);

constexpr double kChi2_95_2dof = 5.991464547107979;  // 95 % quantile of chi-square with 2 dof
constexpr int kAnchorHalfPx = 6;                       // anchors: filled squares 13 px wide
constexpr int kAgentRadiusPx = 7;                      // true position: filled disc
constexpr int kHudTopPx = 34, kHudBottomPx = 26;       // text bands kept free of the world
constexpr int kShotWidth = 1200, kShotHeight = 520;    // --screenshot size [px]
constexpr double kLinkHoldS = 0.2;                     // a TWR link is "active" this long after an update [s]

struct Bounds {
  double x0_m, y0_m, x1_m, y1_m;
};

/// The world box to show: anchors, the zone when limited, and the agents' positions (in
/// `first`, the first epoch's views), with a margin.
Bounds world_bounds(const Params& p, const std::vector<AgentView>& first);

/// Metres -> pixels (x right, y down, origin at the top-left pixel corner), with pan and zoom.
class Viewport {
 public:
  Viewport() = default;
  /// Fits `b` into the part of a w x h image between the HUD bands, equal scale on both axes.
  Viewport(const Bounds& b, int width_px, int height_px);
  void to_pixel(double x_m, double y_m, double& px, double& py) const;
  void to_world(double px, double py, double& x_m, double& y_m) const;
  double px_per_m() const { return scale_; }
  int width() const { return w_; }
  int height() const { return h_; }
  /// Drag: the world moves with the cursor by (dx, dy) pixels.
  void pan_px(double dx, double dy);
  /// Scroll: scales by `factor` keeping the world point under (px, py) fixed.
  void zoom_at(double factor, double px, double py);
  /// Window resized: keeps the centre and the scale.
  void resize(int width_px, int height_px);

 private:
  double cx_m_ = 0, cy_m_ = 0, scale_ = 1;  // world point at the centre of the world area, px per m
  int w_ = 1, h_ = 1;
};

struct Link {
  int a, b;  // agents (a < b)
};

/// The state to draw. update() is called from the observer with each epoch.
class Scene {
 public:
  explicit Scene(const Scenario& s);
  Scene(const Params& p, const std::vector<bool>& anchor_enabled);
  void update(int64_t tick, const std::vector<AgentView>& agents, const std::vector<MeasurementEvent>& events);

  // Static part.
  std::vector<Point2> anchors;
  std::vector<bool> anchor_enabled;
  bool limited = false;
  double zone_cx_m = 0, zone_cy_m = 0, zone_w_m = 0, zone_h_m = 0;
  std::vector<Obstacle> obstacles;  // the preferences' polygons (drawn whether the channel is on or not)
  double radio_height_m = 1.0;      // flow_height_m: where the channel puts the agents' radios (prisms, issue 19)
  int sim_hz = 1000;
  std::string title;

  // Dynamic part.
  int64_t tick = 0;
  bool have_agents = false;
  std::vector<AgentView> agents;
  std::vector<AgentView> first_agents;  // the first epoch's views (for world_bounds)
  std::vector<std::vector<float>> trails;      // per agent: x0 y0 x1 y1 ... of the true path
  std::vector<std::vector<float>> est_trails;  // the same for the estimate
  std::vector<Link> active_links() const;
  /// True when the segment between the two agents' true positions crosses an obstacle (NLOS).
  bool link_nlos(const Link& l) const;
  // HUD state, set by the window.
  double rtf = 0;  // 0 = as fast as possible
  bool paused = false, finished = false, show_keys = false;

  double sim_time_s() const { return static_cast<double>(tick) / sim_hz; }
  /// "T 12.34 S   RTF 1X   PAUSED" and the like.
  std::string status_line() const;

 private:
  std::vector<int64_t> last_twr_;  // [a * n + b]: tick of the latest applied TWR between a and b
  std::vector<int64_t> last_trail_tick_;
};

/// 95 % covariance ellipse of a 2x2 covariance: semi-axes [m] and the angle of the first axis [rad].
void ellipse_95(double pxx, double pxy, double pyy, double& a_m, double& b_m, double& angle_rad);

}  // namespace uwbsim::viz
