#include "flight.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/text.h"
#include "uwbsim/error.h"

namespace uwbsim::realflight {
namespace {

// One CSV file read row by row against the header it must have; every error names file:line:column.
class Csv {
 public:
  Csv(const std::string& dir, const char* name, const std::vector<std::string>& header, bool required)
      : path_(dir + "/" + name), header_(header) {
    std::error_code ec;
    if (!std::filesystem::exists(path_, ec)) {
      if (required)
        throw InputError(path_, "", "missing from the flight folder",
                         "the files of a flight in the layout of shared/data/util-flights (docs/real_flights.md)");
      return;
    }
    in_.open(path_);
    if (!in_) throw InputError(path_, "", "cannot be opened", "a readable CSV file");
    present_ = true;
    std::string line;
    if (!next_line(line)) throw InputError(path_ + ":1", "", "empty file", "the header " + joined());
    if (split_fields(line) != header_) throw InputError(path_ + ":1:1", "", "header '" + line + "'", "the header " + joined());
  }
  bool present() const { return present_; }
  const std::string& path() const { return path_; }
  int line() const { return line_; }
  /// The next row's fields, false at the end of the file.
  bool row() {
    std::string line;
    for (;;) {
      if (!next_line(line)) return false;
      if (!line.empty()) break;
    }
    fields_ = split_fields(line);
    if (fields_.size() != header_.size())
      throw InputError(where(static_cast<int>(std::min(fields_.size(), header_.size())) + 1), "",
                       std::to_string(fields_.size()) + " fields (a truncated or malformed row)",
                       std::to_string(header_.size()) + " fields as in the header " + joined());
    ++rows_;
    return true;
  }
  int rows() const { return rows_; }
  std::string where(int column) const { return path_ + ":" + std::to_string(line_) + ":" + std::to_string(column); }
  double number(size_t c) const {
    const std::string& t = fields_[c];
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      throw InputError(where(static_cast<int>(c) + 1), header_[c], "'" + t + "' is not a number", "a finite decimal number");
    return v;
  }
  int integer(size_t c) const {
    const std::string& t = fields_[c];
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || *end != '\0' || errno == ERANGE || v < 0 || v > 1000000)
      throw InputError(where(static_cast<int>(c) + 1), header_[c], "'" + t + "' is not an id", "an integer in 0 .. 1000000");
    return static_cast<int>(v);
  }
  const std::string& text(size_t c) const { return fields_[c]; }
  /// Column 1 must be a time not before the previous row's.
  double time() {
    const double t = number(0);
    if (rows_ > 1 && t < last_t_)
      throw InputError(where(1), header_[0], "time " + fields_[0] + " s is before the previous row's", "times in increasing order");
    last_t_ = t;
    return t;
  }
  void need_rows(int n) const {
    if (present_ && rows_ < n)
      throw InputError(path_ + ":" + std::to_string(line_ + 1), "",
                       std::to_string(rows_) + " rows (a truncated file)", "at least " + std::to_string(n) + " rows");
  }

 private:
  bool next_line(std::string& line) {
    if (!std::getline(in_, line)) {
      if (in_.bad()) throw InputError(path_, "", "read error", "a readable file");
      return false;
    }
    ++line_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  std::string joined() const {
    std::string s;
    for (const std::string& h : header_) s += (s.empty() ? "" : ",") + h;
    return "'" + s + "'";
  }
  std::string path_;
  std::vector<std::string> header_;
  std::ifstream in_;
  bool present_ = false;
  int line_ = 0, rows_ = 0;
  double last_t_ = 0;
  std::vector<std::string> fields_;
};

}  // namespace

int Flight::anchor_index(int id) const {
  for (size_t i = 0; i < anchors.size(); ++i)
    if (anchors[i].id == id) return static_cast<int>(i);
  return -1;
}

Vec3 rotate(const Quat& q, const Vec3& v) {
  // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
  const double tx = 2 * (q.y * v.z - q.z * v.y), ty = 2 * (q.z * v.x - q.x * v.z), tz = 2 * (q.x * v.y - q.y * v.x);
  return {v.x + q.w * tx + (q.y * tz - q.z * ty), v.y + q.w * ty + (q.z * tx - q.x * tz),
          v.z + q.w * tz + (q.x * ty - q.y * tx)};
}

Flight load_flight(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError(dir, "--real-flight", "is not a folder", "an unpacked flight folder of shared/data/util-flights");
  Flight f;
  f.dir = dir;
  f.name = std::filesystem::path(dir).lexically_normal().filename().string();
  if (f.name.empty()) f.name = std::filesystem::path(dir).lexically_normal().parent_path().filename().string();

  Csv an(dir, "anchors.csv", {"id", "x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}, true);
  std::set<int> ids;
  while (an.row()) {
    Anchor a{an.integer(0), {an.number(1), an.number(2), an.number(3)}};
    for (size_t c = 4; c < 8; ++c) an.number(c);  // the orientation must be numbers too (unused)
    if (!ids.insert(a.id).second) throw InputError(an.where(1), "id", "anchor " + an.text(0) + " listed twice", "each id once");
    f.anchors.push_back(a);
  }
  an.need_rows(2);

  Csv im(dir, "imu.csv", {"t_s", "acc_x_mps2", "acc_y_mps2", "acc_z_mps2", "gyro_x_radps", "gyro_y_radps", "gyro_z_radps"}, true);
  while (im.row())
    f.imu.push_back({im.time(), {im.number(1), im.number(2), im.number(3)}, {im.number(4), im.number(5), im.number(6)}});
  im.need_rows(2);

  Csv td(dir, "tdoa.csv", {"t_s", "idA", "idB", "tdoa_m"}, true);
  while (td.row()) {
    TdoaSample s{td.time(), td.integer(1), td.integer(2), td.number(3), td.line()};
    if (!ids.count(s.id_a)) throw InputError(td.where(2), "idA", "anchor " + td.text(1) + " is not in anchors.csv", "an id of anchors.csv");
    if (!ids.count(s.id_b)) throw InputError(td.where(3), "idB", "anchor " + td.text(2) + " is not in anchors.csv", "an id of anchors.csv");
    if (s.id_a == s.id_b) throw InputError(td.where(3), "idB", "the same anchor as idA", "two different anchors");
    f.tdoa.push_back(s);
  }
  td.need_rows(1);

  Csv gt(dir, "gt_pose.csv", {"t_s", "x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}, true);
  while (gt.row()) {
    PoseSample p{gt.time(), {gt.number(1), gt.number(2), gt.number(3)}, {gt.number(4), gt.number(5), gt.number(6), gt.number(7)}};
    const double n = std::sqrt(p.q.x * p.q.x + p.q.y * p.q.y + p.q.z * p.q.z + p.q.w * p.q.w);
    if (!(std::fabs(n - 1) < 0.01))
      throw InputError(gt.where(5), "qx", "the quaternion's norm is " + std::to_string(n), "a unit quaternion (qx, qy, qz, qw)");
    p.q = {p.q.x / n, p.q.y / n, p.q.z / n, p.q.w / n};
    f.truth.push_back(p);
  }
  gt.need_rows(2);

  Csv tf(dir, "tof.csv", {"t_s", "tof_m"}, false);
  while (tf.row()) f.tof.push_back({tf.time(), tf.number(1)});
  f.has_tof = tf.present();
  tf.need_rows(1);

  Csv fl(dir, "flow.csv", {"t_s", "dpixel_x", "dpixel_y"}, false);
  while (fl.row()) f.flow.push_back({fl.time(), fl.number(1), fl.number(2)});
  f.has_flow = fl.present();
  fl.need_rows(1);

  Csv ob(dir, "obstacles.csv", {"obstacle", "corner", "x_m", "y_m", "z_bottom_m", "z_top_m"}, false);
  while (ob.row()) {
    const std::string& name = ob.text(0);
    if (name.empty()) throw InputError(ob.where(1), "obstacle", "empty name", "the obstacle's name");
    if (f.obstacles.empty() || f.obstacles.back().name != name) {
      for (const FlightObstacle& o : f.obstacles)
        if (o.name == name) throw InputError(ob.where(1), "obstacle", "corners of '" + name + "' not together", "each obstacle's corners in consecutive rows");
      f.obstacles.push_back({name, {}, ob.number(4), ob.number(5)});
      // Issue 19: the obstacle is the prism z_bottom_m..z_top_m for the channel's 3-D link test.
      if (!(ob.number(5) > ob.number(4)))
        throw InputError(ob.where(6), "z_top_m", "z_top_m " + ob.text(5) + " is not above z_bottom_m " + ob.text(4),
                         "z_bottom_m < z_top_m");
    }
    FlightObstacle& o = f.obstacles.back();
    if (ob.number(4) != o.z_bottom_m || ob.number(5) != o.z_top_m)
      throw InputError(ob.where(ob.number(4) != o.z_bottom_m ? 5 : 6), ob.number(4) != o.z_bottom_m ? "z_bottom_m" : "z_top_m",
                       "obstacle '" + name + "' changes height between its corners", "the same z_bottom_m, z_top_m on every corner row");
    if (ob.integer(1) != static_cast<int>(o.corners.size()))
      throw InputError(ob.where(2), "corner", "corner " + ob.text(1), "corners numbered 0, 1, 2, ... per obstacle");
    o.corners.push_back({ob.number(2), ob.number(3), 0});
  }
  for (const FlightObstacle& o : f.obstacles)
    if (o.corners.size() < 3) throw InputError(ob.path(), "corner", "obstacle '" + o.name + "' has fewer than 3 corners", "a footprint polygon");
  return f;
}

PoseSample truth_at(const Flight& f, double t_s, size_t& hint) {
  const std::vector<PoseSample>& g = f.truth;
  if (t_s <= g.front().t_s) return g.front();
  if (t_s >= g.back().t_s) return g.back();
  if (hint >= g.size() - 1 || g[hint].t_s > t_s) hint = 0;
  while (g[hint + 1].t_s < t_s) ++hint;
  const PoseSample& a = g[hint];
  const PoseSample& b = g[hint + 1];
  const double u = b.t_s > a.t_s ? (t_s - a.t_s) / (b.t_s - a.t_s) : 0.0;
  PoseSample r;
  r.t_s = t_s;
  r.p_m = {a.p_m.x + u * (b.p_m.x - a.p_m.x), a.p_m.y + u * (b.p_m.y - a.p_m.y), a.p_m.z + u * (b.p_m.z - a.p_m.z)};
  const double s = (a.q.x * b.q.x + a.q.y * b.q.y + a.q.z * b.q.z + a.q.w * b.q.w) < 0 ? -1.0 : 1.0;
  Quat q{a.q.x + u * (s * b.q.x - a.q.x), a.q.y + u * (s * b.q.y - a.q.y), a.q.z + u * (s * b.q.z - a.q.z),
         a.q.w + u * (s * b.q.w - a.q.w)};
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  r.q = {q.x / n, q.y / n, q.z / n, q.w / n};
  return r;
}

}  // namespace uwbsim::realflight
