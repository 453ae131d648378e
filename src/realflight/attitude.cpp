#include "attitude.h"

#include <cmath>

namespace uwbsim::realflight {

void Mahony::init_from_accel(const Vec3& a) {
  // The body z axis along the measured up: roll = atan2(ay, az), pitch = atan2(-ax, sqrt(ay^2 + az^2)).
  const double roll = std::atan2(a.y, a.z), pitch = std::atan2(-a.x, std::sqrt(a.y * a.y + a.z * a.z));
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2), cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  q_ = {sr * cp, cr * sp, -sr * sp, cr * cp};  // q = q_pitch(y) * q_roll(x), yaw 0
  integral_ = {};
}

void Mahony::update(const Vec3& gyro, const Vec3& acc, double dt) {
  Vec3 w = gyro;
  const double n = std::sqrt(acc.x * acc.x + acc.y * acc.y + acc.z * acc.z);
  if (n > 0) {
    const Vec3 a{acc.x / n, acc.y / n, acc.z / n};
    // The world's up seen in the body frame: R^T (0, 0, 1), the third row of R.
    const Quat& q = q_;
    const Vec3 v{2 * (q.x * q.z - q.w * q.y), 2 * (q.w * q.x + q.y * q.z), q.w * q.w - q.x * q.x - q.y * q.y + q.z * q.z};
    // Error: the rotation that takes the predicted up onto the measured one.
    const Vec3 e{a.y * v.z - a.z * v.y, a.z * v.x - a.x * v.z, a.x * v.y - a.y * v.x};
    if (g_.two_ki > 0) {
      integral_.x += 0.5 * g_.two_ki * e.x * dt;
      integral_.y += 0.5 * g_.two_ki * e.y * dt;
      integral_.z += 0.5 * g_.two_ki * e.z * dt;
    }
    // sensfusion6 forms the error with half of v and adds twoKp times it: Kp e here.
    w.x += 0.5 * g_.two_kp * e.x + integral_.x;
    w.y += 0.5 * g_.two_kp * e.y + integral_.y;
    w.z += 0.5 * g_.two_kp * e.z + integral_.z;
  }
  // q' = q + 0.5 q (0, w) dt, renormalised.
  const Quat q = q_;
  const double h = 0.5 * dt;
  Quat r{q.x + h * (q.w * w.x + q.y * w.z - q.z * w.y), q.y + h * (q.w * w.y + q.z * w.x - q.x * w.z),
         q.z + h * (q.w * w.z + q.x * w.y - q.y * w.x), q.w - h * (q.x * w.x + q.y * w.y + q.z * w.z)};
  const double m = std::sqrt(r.x * r.x + r.y * r.y + r.z * r.z + r.w * r.w);
  q_ = {r.x / m, r.y / m, r.z / m, r.w / m};
}

double yaw_of(const Quat& q) { return std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)); }

double r22_of(const Quat& q) { return 1 - 2 * (q.x * q.x + q.y * q.y); }

}  // namespace uwbsim::realflight
