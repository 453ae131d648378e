// A recorded real flight (issue 19, SPEC 10; docs/real_flights.md): the files of one flight folder in
// the layout of shared/data/util-flights (UTIL, Zhao et al., IJRR 2024), read strictly. A missing,
// truncated or malformed file is an InputError naming file:line:column and what was expected, before
// anything is run or written.
#pragma once
#include <string>
#include <vector>

namespace uwbsim::realflight {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

/// Hamilton quaternion (body -> world), w last as in the files.
struct Quat {
  double x = 0, y = 0, z = 0, w = 1;
};

struct ImuSample {
  double t_s;
  Vec3 acc_mps2;   // specific force, body frame (x forward, y left, z up)
  Vec3 gyro_radps;  // body rates
};

/// One raw TDOA: tdoa_m = |p_tag - a_B| - |p_tag - a_A| (util-flights.md: checked against the truth).
struct TdoaSample {
  double t_s;
  int id_a, id_b;  // anchor ids as in anchors.csv
  double tdoa_m;
  int line;  // in tdoa.csv
};

struct PoseSample {
  double t_s;
  Vec3 p_m;
  Quat q;
};

struct TofSample {
  double t_s, range_m;
};

/// Raw PMW3901 counts of one frame as logged (flowdeck driver: body-x motion is -dpixel_y).
struct FlowSample {
  double t_s, dpixel_x, dpixel_y;
};

struct Anchor {
  int id;
  Vec3 p_m;
};

/// One obstacle: the footprint polygon (corners in file order) and its vertical extent.
struct FlightObstacle {
  std::string name;
  std::vector<Vec3> corners;  // z unused
  double z_bottom_m = 0, z_top_m = 0;
};

struct Flight {
  std::string dir, name;
  std::vector<Anchor> anchors;
  std::vector<ImuSample> imu;
  std::vector<TdoaSample> tdoa;
  std::vector<PoseSample> truth;
  std::vector<TofSample> tof;    // empty when the flight has no tof.csv
  std::vector<FlowSample> flow;  // empty when the flight has no flow.csv
  std::vector<FlightObstacle> obstacles;
  bool has_tof = false, has_flow = false;
  /// Index in `anchors` of an anchor id, -1 if none.
  int anchor_index(int id) const;
};

/// Reads the flight folder `dir`: anchors.csv, imu.csv, tdoa.csv, gt_pose.csv (required), tof.csv,
/// flow.csv, obstacles.csv (optional). Throws InputError (exit 2) naming file:line:column.
Flight load_flight(const std::string& dir);

/// The truth pose at time t (linear in position, nlerp in attitude between the two nearest samples;
/// the end sample held outside). `hint` speeds up monotone queries.
PoseSample truth_at(const Flight& f, double t_s, size_t& hint);

/// v rotated by q (body -> world).
Vec3 rotate(const Quat& q, const Vec3& v);

}  // namespace uwbsim::realflight
