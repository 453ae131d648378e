// A synthetic flight as the drone's estimator sees it, one command per call into upstream's
// filter: applied to a CfFilter, or written as the tape the standalone run reads (hex floats).
#pragma once
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "estimators/crazyflie/cf_filter.h"
#include "estimators/crazyflie/lift.h"

namespace cftest {

using namespace uwbsim::crazyflie;

struct Cmd {
  enum Kind { kImu, kLoop, kEnd, kTdoa, kDist, kRel, kTof, kFlow } kind;
  uint32_t ms = 0;
  ImuSample imu{};
  tdoaMeasurement_t tdoa{};
  distanceMeasurement_t dist{};
  tofMeasurement_t tof{};
  flowMeasurement_t flow{};
};

struct Flight {
  float x0, y0, z0, vx0, vy0, sxy, sv;
  std::vector<Cmd> cmds;
};

inline std::string hx(float v) {
  char b[64];
  std::snprintf(b, sizeof b, "%a", static_cast<double>(v));
  return b;
}

inline std::string tape(const Flight& f) {
  std::string s = "init " + hx(f.x0) + " " + hx(f.y0) + " " + hx(f.z0) + " " + hx(f.vx0) + " " + hx(f.vy0) + " " +
                  hx(f.sxy) + " " + hx(f.sv) + " 0\n";
  for (const Cmd& c : f.cmds) {
    switch (c.kind) {
      case Cmd::kImu:
        s += "imu " + hx(c.imu.acc_g.x) + " " + hx(c.imu.acc_g.y) + " " + hx(c.imu.acc_g.z) + " " + hx(c.imu.gyro_dps.x) +
             " " + hx(c.imu.gyro_dps.y) + " " + hx(c.imu.gyro_dps.z) + "\n";
        break;
      case Cmd::kLoop: s += "loop " + std::to_string(c.ms) + "\n"; break;
      case Cmd::kEnd: s += "end " + std::to_string(c.ms) + "\n"; break;
      case Cmd::kTdoa: {
        const tdoaMeasurement_t& t = c.tdoa;
        s += "tdoa " + hx(t.anchorPositions[0].x) + " " + hx(t.anchorPositions[0].y) + " " + hx(t.anchorPositions[0].z) +
             " " + hx(t.anchorPositions[1].x) + " " + hx(t.anchorPositions[1].y) + " " + hx(t.anchorPositions[1].z) + " " +
             hx(t.distanceDiff) + " " + hx(t.stdDev) + " " + std::to_string(c.ms) + "\n";
        break;
      }
      case Cmd::kDist:
      case Cmd::kRel:
        s += std::string(c.kind == Cmd::kDist ? "dist " : "rel ") + hx(c.dist.x) + " " + hx(c.dist.y) + " " +
             hx(c.dist.z) + " " + hx(c.dist.distance) + " " + hx(c.dist.stdDev) + "\n";
        break;
      case Cmd::kTof: s += "tof " + hx(c.tof.distance) + " " + hx(c.tof.stdDev) + "\n"; break;
      case Cmd::kFlow:
        s += "flow " + hx(c.flow.dpixelx) + " " + hx(c.flow.dpixely) + " " + hx(c.flow.stdDevX) + " " +
             hx(c.flow.stdDevY) + " " + hx(c.flow.dt) + "\n";
        break;
    }
  }
  return s + "print\n";
}

inline void init(CfFilter& f, const Flight& fl) { f.init(fl.x0, fl.y0, fl.z0, fl.vx0, fl.vy0, fl.sxy, fl.sv, 0); }

inline void apply(CfFilter& f, const Cmd& c) {
  switch (c.kind) {
    case Cmd::kImu: f.imu(c.imu); break;
    case Cmd::kLoop: f.loop_begin(c.ms); break;
    case Cmd::kEnd: f.loop_end(c.ms); break;
    case Cmd::kTdoa: f.tdoa(c.tdoa, c.ms); break;
    case Cmd::kDist: f.distance(c.dist); break;
    case Cmd::kRel: f.distance_relative(c.dist); break;
    case Cmd::kTof: f.tof(c.tof); break;
    case Cmd::kFlow: f.flow(c.flow); break;
  }
}

/// S, P and q as the standalone run prints them.
inline std::string state_hex(const CfFilter& f) {
  const CfState d = f.state();
  std::string s;
  for (float v : d.S) s += hx(v) + " ";
  for (float v : d.P) s += hx(v) + " ";
  for (float v : d.q) s += hx(v) + " ";
  return s;
}

/// A circle of radius r_m at speed v_mps and height 1 m, banked as the quadrotor flies it, for
/// duration_ms; the sensors as the drone's: IMU each ms, TDoA (8 anchors at two heights) at 50 Hz,
/// ToF at 40 Hz, flow at 100 Hz, a peer distance at 10 Hz and a relative one at 5 Hz.
inline Flight circle(uint32_t seed, double r_m, double v_mps, uint32_t duration_ms) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double g = 9.81, h = 1.0, w = v_mps / r_m, phase = 0.3 * seed;
  const double anchors[8][3] = {{-4, -3, 0.2}, {4, -3, 2.5}, {4, 3, 0.2}, {-4, 3, 2.5},
                                {-4, -3, 2.5}, {4, -3, 0.2}, {4, 3, 2.5}, {-4, 3, 0.2}};
  auto pos = [&](double t, double& x, double& y, double& vx, double& vy, double& ax, double& ay) {
    const double a = phase + w * t;
    x = r_m * std::cos(a), y = r_m * std::sin(a);
    vx = -v_mps * std::sin(a), vy = v_mps * std::cos(a);
    ax = -v_mps * w * std::cos(a), ay = -v_mps * w * std::sin(a);
  };
  // Tilt that gives the acceleration (SPEC 3.1): ay = -sin(phi) T, ax = cos(phi) sin(theta) T, T cos(phi) cos(theta) = g.
  auto tilt = [&](double ax, double ay, double& roll, double& pitch) {
    pitch = std::atan2(ax, g);
    roll = std::atan2(-ay * std::cos(pitch), g);
  };
  Flight f;
  double x, y, vx, vy, ax, ay;
  pos(0, x, y, vx, vy, ax, ay);
  f.x0 = static_cast<float>(x + 0.05), f.y0 = static_cast<float>(y - 0.05), f.z0 = static_cast<float>(h);
  f.vx0 = static_cast<float>(vx), f.vy0 = static_cast<float>(vy), f.sxy = 0.1f, f.sv = 0.1f;
  double roll0, pitch0;
  tilt(ax, ay, roll0, pitch0);
  for (uint32_t ms = 1; ms <= duration_ms; ++ms) {
    const double t = ms * 1e-3;
    pos(t, x, y, vx, vy, ax, ay);
    double roll, pitch;
    tilt(ax, ay, roll, pitch);
    const BodyImu b = lift_imu(ax + 0.01 * n01(rng), ay + 0.01 * n01(rng), roll, pitch, (roll - roll0) / 1e-3,
                               (pitch - pitch0) / 1e-3, g);
    roll0 = roll, pitch0 = pitch;
    Cmd c{};
    c.kind = Cmd::kImu;
    c.imu.acc_g.x = static_cast<float>(b.fx_mps2 / g), c.imu.acc_g.y = static_cast<float>(b.fy_mps2 / g);
    c.imu.acc_g.z = static_cast<float>(b.fz_mps2 / g);
    const double r2d = 180.0 / M_PI;
    c.imu.gyro_dps.x = static_cast<float>(b.wx_radps * r2d), c.imu.gyro_dps.y = static_cast<float>(b.wy_radps * r2d);
    c.imu.gyro_dps.z = static_cast<float>(b.wz_radps * r2d);
    f.cmds.push_back(c);
    f.cmds.push_back(Cmd{Cmd::kLoop, ms});
    if (ms % 20 == 0) {
      Cmd m{Cmd::kTdoa, ms};
      const int i = static_cast<int>(ms / 20) % 8, j = (i + 1 + static_cast<int>(ms / 160) % 7) % 8;
      const double* a0 = anchors[i];
      const double* a1 = anchors[j];
      const double d0 = std::hypot(std::hypot(x - a0[0], y - a0[1]), h - a0[2]);
      const double d1 = std::hypot(std::hypot(x - a1[0], y - a1[1]), h - a1[2]);
      point_t& p0 = m.tdoa.anchorPositions[0];  // distanceDiff = d1 - d0
      point_t& p1 = m.tdoa.anchorPositions[1];
      p0.x = static_cast<float>(a0[0]), p0.y = static_cast<float>(a0[1]), p0.z = static_cast<float>(a0[2]);
      p1.x = static_cast<float>(a1[0]), p1.y = static_cast<float>(a1[1]), p1.z = static_cast<float>(a1[2]);
      m.tdoa.distanceDiff = static_cast<float>(d1 - d0 + 0.22 * n01(rng));
      m.tdoa.stdDev = 0.22f;
      f.cmds.push_back(m);
    }
    if (ms % 25 == 0) {
      Cmd m{Cmd::kTof, ms};
      m.tof.distance = static_cast<float>(tof_range_m(h, roll, pitch) + 0.005 * n01(rng));
      m.tof.stdDev = 0.005f;
      f.cmds.push_back(m);
    }
    if (ms % 10 == 0) {  // counts over 10 ms: translation over the height minus the rotation (mm_flow's model)
      Cmd m{Cmd::kFlow, ms};
      const double k = 35.0 / 0.71674 * 10.0, dt = 0.01;
      m.flow.dpixelx = static_cast<float>(k * dt * (vx / h - b.wy_radps) + 2.0 * n01(rng));
      m.flow.dpixely = static_cast<float>(k * dt * (vy / h + b.wx_radps) + 2.0 * n01(rng));
      m.flow.stdDevX = m.flow.stdDevY = 2.0f;
      m.flow.dt = static_cast<float>(dt);
      f.cmds.push_back(m);
    }
    if (ms % 100 == 50 || ms % 150 == 75) {  // a peer at the origin, 1.5 m up: absolute, or relative to the estimate
      Cmd m{ms % 100 == 50 ? Cmd::kDist : Cmd::kRel, ms};
      const double d = std::hypot(std::hypot(x, y), h - 1.5) + 0.1 * n01(rng);
      m.dist.x = 0, m.dist.y = 0, m.dist.z = 1.5f;
      m.dist.distance = static_cast<float>(d);
      m.dist.stdDev = 0.1f;
      if (m.kind == Cmd::kRel) {  // the anchor relative to where the state will be: truth offsets here
        m.dist.x = static_cast<float>(-x), m.dist.y = static_cast<float>(-y), m.dist.z = static_cast<float>(1.5 - h);
      }
      f.cmds.push_back(m);
    }
    f.cmds.push_back(Cmd{Cmd::kEnd, ms});
  }
  return f;
}

}  // namespace cftest
