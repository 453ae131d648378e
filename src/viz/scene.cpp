#include "scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "../radio/channel/channel.h"

namespace uwbsim::viz {
namespace {

constexpr Rgb kAgentColors[] = {{214, 39, 40},  {31, 119, 180}, {44, 160, 44},  {255, 127, 14},
                                {148, 103, 189}, {23, 190, 207}, {227, 119, 194}, {140, 86, 75}};
constexpr int64_t kNever = std::numeric_limits<int64_t>::min() / 2;

}  // namespace

Rgb agent_color(int k) { return kAgentColors[static_cast<unsigned>(k) % 8]; }

Rgb trail_color(int k) {
  const Rgb c = agent_color(k);
  auto lighten = [](uint8_t v) { return static_cast<uint8_t>(v + (255 - v) * 11 / 20); };
  return {lighten(c.r), lighten(c.g), lighten(c.b)};
}

Bounds world_bounds(const Params& p, const std::vector<AgentView>& first) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  auto add = [&](double x, double y) {
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  };
  for (const Point2& a : p.anchors) add(a.x_m, a.y_m);
  if (p.coverage == "limited") {
    add(p.zone_center_x_m - 0.5 * p.zone_size_x_m, p.zone_center_y_m - 0.5 * p.zone_size_y_m);
    add(p.zone_center_x_m + 0.5 * p.zone_size_x_m, p.zone_center_y_m + 0.5 * p.zone_size_y_m);
  }
  for (const AgentView& v : first) add(v.true_x_m, v.true_y_m);
  if (!(x0 <= x1)) x0 = y0 = -5, x1 = y1 = 5;
  const double margin_m = 1.5;
  return {x0 - margin_m, y0 - margin_m, x1 + margin_m, y1 + margin_m};
}

Viewport::Viewport(const Bounds& b, int width_px, int height_px) : w_(std::max(1, width_px)), h_(std::max(1, height_px)) {
  const double area_h = std::max(1, h_ - kHudTopPx - kHudBottomPx);
  scale_ = std::min(w_ / std::max(1e-9, b.x1_m - b.x0_m), area_h / std::max(1e-9, b.y1_m - b.y0_m));
  cx_m_ = 0.5 * (b.x0_m + b.x1_m);
  cy_m_ = 0.5 * (b.y0_m + b.y1_m);
}

void Viewport::to_pixel(double x_m, double y_m, double& px, double& py) const {
  px = 0.5 * w_ + (x_m - cx_m_) * scale_;
  py = kHudTopPx + 0.5 * (h_ - kHudTopPx - kHudBottomPx) - (y_m - cy_m_) * scale_;
}

void Viewport::to_world(double px, double py, double& x_m, double& y_m) const {
  x_m = cx_m_ + (px - 0.5 * w_) / scale_;
  y_m = cy_m_ - (py - kHudTopPx - 0.5 * (h_ - kHudTopPx - kHudBottomPx)) / scale_;
}

void Viewport::pan_px(double dx, double dy) {
  cx_m_ -= dx / scale_;
  cy_m_ += dy / scale_;
}

void Viewport::zoom_at(double factor, double px, double py) {
  if (!(factor > 0) || !std::isfinite(factor)) return;
  double x, y;
  to_world(px, py, x, y);
  scale_ = std::clamp(scale_ * factor, 0.5, 5000.0);
  double qx, qy;
  to_pixel(x, y, qx, qy);
  pan_px(px - qx, py - qy);
}

void Viewport::resize(int width_px, int height_px) {
  w_ = std::max(1, width_px);
  h_ = std::max(1, height_px);
}

Scene::Scene(const Scenario& s) : Scene(s.prefs, s.anchor_enabled) {}

Scene::Scene(const Params& p, const std::vector<bool>& enabled)
    : anchors(p.anchors),
      anchor_enabled(enabled),
      limited(p.coverage == "limited"),
      zone_cx_m(p.zone_center_x_m),
      zone_cy_m(p.zone_center_y_m),
      zone_w_m(p.zone_size_x_m),
      zone_h_m(p.zone_size_y_m),
      obstacles(p.obstacles),
      radio_height_m(p.flow_height_m),
      sim_hz(p.sim_hz) {
  anchor_enabled.resize(anchors.size(), true);
  char b[160];
  std::snprintf(b, sizeof b, "UWB SWARMULATOR  N=%d  %s  %s  F=%g HZ  SEED %llu", p.agents, p.scheme.c_str(),
                p.coverage.c_str(), p.ranging_hz, static_cast<unsigned long long>(p.seed));
  title = b;
  const size_t n = static_cast<size_t>(p.agents);
  trails.assign(n, {});
  est_trails.assign(n, {});
  last_twr_.assign(n * n, kNever);
  last_trail_tick_.assign(n, kNever);
}

void Scene::update(int64_t t, const std::vector<AgentView>& views, const std::vector<MeasurementEvent>& events) {
  tick = t;
  agents = views;
  if (!have_agents) {
    first_agents = views;
    have_agents = true;
  }
  const size_t n = trails.size();
  for (const MeasurementEvent& e : events) {
    if (e.kind != MeasurementEvent::kTwr || !e.applied) continue;
    const size_t a = static_cast<size_t>(std::min(e.from, e.receiver)), b = static_cast<size_t>(std::max(e.from, e.receiver));
    if (a < n && b < n) last_twr_[a * n + b] = e.tick;
  }
  const int64_t trail_every = std::max(1, sim_hz / 50);  // a trail point every 20 ms
  for (const AgentView& v : views) {
    const size_t i = static_cast<size_t>(v.id);
    if (i >= n || t - last_trail_tick_[i] < trail_every) continue;
    last_trail_tick_[i] = t;
    trails[i].push_back(static_cast<float>(v.true_x_m));
    trails[i].push_back(static_cast<float>(v.true_y_m));
    est_trails[i].push_back(static_cast<float>(v.est_x_m));
    est_trails[i].push_back(static_cast<float>(v.est_y_m));
  }
}

std::vector<Link> Scene::active_links() const {
  std::vector<Link> out;
  const size_t n = trails.size();
  const int64_t hold = static_cast<int64_t>(kLinkHoldS * sim_hz);
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b)
      if (tick - last_twr_[a * n + b] <= hold) out.push_back({static_cast<int>(a), static_cast<int>(b)});
  return out;
}

bool Scene::link_nlos(const Link& l) const {
  if (static_cast<size_t>(l.a) >= agents.size() || static_cast<size_t>(l.b) >= agents.size()) return false;
  const Point2 a{agents[static_cast<size_t>(l.a)].true_x_m, agents[static_cast<size_t>(l.a)].true_y_m};
  const Point2 b{agents[static_cast<size_t>(l.b)].true_x_m, agents[static_cast<size_t>(l.b)].true_y_m};
  for (const Obstacle& o : obstacles)
    if (o.bounded() ? channel::segment_meets_prism(o.ring, o.z_bottom_m, o.z_top_m, {a.x_m, a.y_m, radio_height_m},
                                                   {b.x_m, b.y_m, radio_height_m})
                    : channel::segment_crosses_ring(o.ring, a, b) || channel::point_in_ring(o.ring, a) ||
                          channel::point_in_ring(o.ring, b))
      return true;
  return false;
}

std::string Scene::status_line() const {
  char b[128];
  char r[32];
  if (rtf > 0)
    std::snprintf(r, sizeof r, "%gX", rtf);
  else
    std::snprintf(r, sizeof r, "MAX");
  std::snprintf(b, sizeof b, "T %.2f S   RTF %s%s", sim_time_s(), r,
                finished ? "   FINISHED: Q TO QUIT" : (paused ? "   PAUSED" : ""));
  return b;
}

void ellipse_95(double pxx, double pxy, double pyy, double& a_m, double& b_m, double& angle_rad) {
  // Eigen-decomposition of the symmetric 2x2 block.
  const double tr = 0.5 * (pxx + pyy), d = std::sqrt(std::max(0.0, 0.25 * (pxx - pyy) * (pxx - pyy) + pxy * pxy));
  const double l1 = std::max(0.0, tr + d), l2 = std::max(0.0, tr - d);
  a_m = std::sqrt(kChi2_95_2dof * l1);
  b_m = std::sqrt(kChi2_95_2dof * l2);
  angle_rad = 0.5 * std::atan2(2 * pxy, pxx - pyy);
}

}  // namespace uwbsim::viz
