// The synthetic flight of tests/realflight/ (issue 19): 8 surveyed 3-D anchors, a rest, a climb, a hover and
// a 1 m circle flown by a quadrotor whose attitude follows its thrust, written as a flight folder of the
// util-flights layout: exact IMU at 1 kHz, TDOA at 100 Hz over consecutive anchors with N(0, 0.05^2) and the
// documented sign, the Vicon pose at 200 Hz, the ToF along the body z axis at 20 Hz.
#pragma once
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "realflight/attitude.h"
#include "realflight/flight.h"
#include "realflight/inputs.h"
#include "test_util.h"
#include "uwbsim/rng.h"

namespace uwbsim::synthflight {

using realflight::Quat;
using realflight::Vec3;

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.81;

inline Quat mul(const Quat& a, const Quat& b) {
  return {a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}
inline Quat conj(const Quat& q) { return {-q.x, -q.y, -q.z, q.w}; }

// The synthetic path: rest 3 s at (1, 0, 0.03), climb to 1.2 m in 2 s, hover 2 s, then a circle of radius
// 1 m at 0.5 rad/s about (0, 0) until 38 s, all smooth (cosine blends, an exponential spin-up), yaw 0.
struct Path {
  static constexpr double kRest = 3, kClimb = 2, kHover = 2, kEnd = 38;
  static Vec3 p(double t) {
    const double z0 = 0.03, z1 = 1.2;
    double z = z0;
    if (t > kRest) z = t < kRest + kClimb ? z0 + (z1 - z0) * 0.5 * (1 - std::cos(kPi * (t - kRest) / kClimb)) : z1;
    double x = 1, y = 0;
    if (t > kRest + kClimb + kHover) {
      const double u = t - kRest - kClimb - kHover;
      // angle with a smooth start: phi = w (u - (1 - exp(-u)))
      const double phi = 0.5 * (u - (1 - std::exp(-u)));
      x = std::cos(phi);
      y = std::sin(phi);
    }
    return {x, y, z};
  }
  static Vec3 a(double t) {  // numerical second derivative (the path is C-infinity in each piece)
    const double h = 1e-3;
    const Vec3 m = p(t - h), c = p(t), q = p(t + h);
    return {(m.x - 2 * c.x + q.x) / (h * h), (m.y - 2 * c.y + q.y) / (h * h), (m.z - 2 * c.z + q.z) / (h * h)};
  }
  // A quadrotor's attitude: body z along the thrust a + g z, yaw 0.
  static Quat q(double t) {
    const Vec3 acc = a(t);
    const Vec3 n{acc.x, acc.y, acc.z + kG};
    const double l = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
    const double pitch = std::atan2(n.x / l, n.z / l), roll = -std::asin(n.y / l);
    const Quat qr{std::sin(roll / 2), 0, 0, std::cos(roll / 2)}, qp{0, std::sin(pitch / 2), 0, std::cos(pitch / 2)};
    return mul(qp, qr);
  }
};

inline const std::vector<Vec3> kAnchors = {{-4, -4, 0.2}, {-4, 4, 2.9}, {4, 4, 0.2}, {4, -4, 2.9},
                                    {-4, -4, 2.9}, {-4, 4, 0.2}, {4, 4, 2.9}, {4, -4, 0.2}};
constexpr double kSigmaTdoa = 0.05;

inline Vec3 tag_of(double t) {
  const Vec3 p = Path::p(t), l = realflight::rotate(Path::q(t), realflight::kTagLeverBody_m);
  return {p.x + l.x, p.y + l.y, p.z + l.z};
}

// Writes the synthetic flight; `flip_sign` writes the TDOA with the opposite sign.
inline std::string write_flight(const std::string& name, bool flip_sign = false) {
  const std::string d = test::temp_dir(name);
  std::ofstream an(d + "/anchors.csv"), imu(d + "/imu.csv"), td(d + "/tdoa.csv"), gt(d + "/gt_pose.csv"), tof(d + "/tof.csv");
  an << "id,x_m,y_m,z_m,qx,qy,qz,qw\n";
  for (size_t i = 0; i < kAnchors.size(); ++i)
    an << i << "," << kAnchors[i].x << "," << kAnchors[i].y << "," << kAnchors[i].z << ",0,0,0,1\n";
  imu << "t_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_radps,gyro_y_radps,gyro_z_radps\n";
  td << "t_s,idA,idB,tdoa_m\n";
  gt << "t_s,x_m,y_m,z_m,qx,qy,qz,qw\n";
  tof << "t_s,tof_m\n";
  Rng noise(7, 0, Purpose::kTdoaNoise);
  char b[256];
  const double dt = 0.001;
  for (int k = 0; k * dt <= Path::kEnd; ++k) {
    const double t = k * dt;
    const Quat q = Path::q(t), q1 = Path::q(t + dt);
    const Vec3 a = Path::a(t);
    // Specific force in the body frame: R^T (a + g z).
    const Vec3 f = realflight::rotate(conj(q), {a.x, a.y, a.z + kG});
    const Quat dq = mul(conj(q), q1);  // body rates: 2 vec(q^-1 q(t + dt)) / dt
    std::snprintf(b, sizeof b, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", t, f.x, f.y, f.z, 2 * dq.x / dt, 2 * dq.y / dt, 2 * dq.z / dt);
    imu << b;
    if (k % 10 == 5) {  // TDOA at 100 Hz over consecutive anchors (TDoA2-like), the documented sign
      const int i = (k / 10) % 8, j = (i + 1) % 8;
      double dd = realflight::tdoa_model_m(tag_of(t), kAnchors[static_cast<size_t>(i)], kAnchors[static_cast<size_t>(j)]) +
                  noise.normal(kSigmaTdoa);
      if (flip_sign) dd = -dd;
      std::snprintf(b, sizeof b, "%.6f,%d,%d,%.6f\n", t, i, j, dd);
      td << b;
    }
    if (k % 5 == 0) {
      const Vec3 p = Path::p(t);
      std::snprintf(b, sizeof b, "%.6f,%.6f,%.6f,%.6f,%.8f,%.8f,%.8f,%.8f\n", t, p.x, p.y, p.z, q.x, q.y, q.z, q.w);
      gt << b;
    }
    if (k % 50 == 0) {  // ToF: the range along the body z axis
      std::snprintf(b, sizeof b, "%.6f,%.6f\n", t, Path::p(t).z / realflight::r22_of(q));
      tof << b;
    }
  }
  return d;
}

}  // namespace uwbsim::synthflight
