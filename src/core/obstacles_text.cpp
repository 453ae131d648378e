// The text forms of the obstacle preference (SPEC 3.6): a ring "x,y; x,y; ..." and the --set form
// "material: ring | material: ring". Rejected at the edge with file, line and key, so the channel
// model can trust its rings. The XML form is radio/channel/obstacles.h.
#include "obstacles_text.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "text.h"
#include "uwbsim/error.h"

namespace uwbsim::channel {

namespace {

double number(const std::string& text, const std::string& where, const std::string& key) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw InputError(where, key, "'" + text + "' is not a number", "'x,y' pairs in metres separated by ';'");
  return v;
}

}  // namespace

std::string number_text(double v) {
  char buf[40];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

double parse_height_m(const std::string& text, const std::string& where, const std::string& key,
                      const std::string& expected) {
  const std::string v = trim(text);
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || errno == ERANGE) throw InputError(where, key, "'" + v + "' is not a number", expected);
  return x;  // inf and nan pass: set_heights names them
}

std::vector<Point2> parse_ring(const std::string& text, const std::string& where, const std::string& key) {
  std::vector<Point2> ring;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    item = trim(item);
    if (item.empty()) continue;
    const size_t c = item.find(',');
    if (c == std::string::npos) throw InputError(where, key, "'" + item + "' is not a point", "'x,y' pairs separated by ';'");
    ring.push_back({number(trim(item.substr(0, c)), where, key), number(trim(item.substr(c + 1)), where, key)});
  }
  if (ring.size() < 4)
    throw InputError(where, key, std::to_string(ring.size()) + " vertices given",
                     "a closed polygon: at least 3 vertices and the first repeated at the end");
  const Point2 f = ring.front(), l = ring.back();
  if (f.x_m != l.x_m || f.y_m != l.y_m)
    throw InputError(where, key, "open polygon (last vertex " + number_text(l.x_m) + "," + number_text(l.y_m) + " is not the first " +
                                     number_text(f.x_m) + "," + number_text(f.y_m) + ")",
                     "a closed polygon: the first vertex repeated at the end");
  double area2 = 0.0;  // shoelace
  for (size_t k = 0; k + 1 < ring.size(); ++k) area2 += ring[k].x_m * ring[k + 1].y_m - ring[k + 1].x_m * ring[k].y_m;
  if (std::fabs(area2) < 1e-12) throw InputError(where, key, "polygon has no area", "at least 3 non-collinear vertices");
  return ring;
}

std::vector<Obstacle> parse_obstacles_text(const std::string& text, const std::string& where) {
  std::vector<Obstacle> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, '|')) {
    item = trim(item);
    if (item.empty()) continue;
    const size_t colon = item.rfind(':');  // the last one: a point has none, a material may (e.g. "a:b")
    if (colon == std::string::npos || trim(item.substr(0, colon)).empty())
      throw InputError(where, "obstacles", "'" + item + "' has no material",
                       "'material: x,y; ...; x,y' items separated by '|'");
    Obstacle o;
    o.material = trim(item.substr(0, colon));
    std::string ring = item.substr(colon + 1);
    const size_t at = ring.rfind('@');  // issue 19: "ring @ z_bottom,z_top"
    if (at != std::string::npos) {
      parse_heights(o, ring.substr(at + 1), where, "obstacles");
      ring = ring.substr(0, at);
    }
    o.ring = parse_ring(ring, where, "obstacles");
    o.where = where;
    out.push_back(std::move(o));
  }
  return out;
}

std::string obstacles_text(const std::vector<Obstacle>& obstacles) {
  std::string s;
  for (const Obstacle& o : obstacles) {
    if (!s.empty()) s += " | ";
    s += o.material + ": " + ring_text(o.ring);
    if (o.bounded()) s += " @ " + heights_text(o);
  }
  return s;
}

void set_heights(Obstacle& o, double z_bottom_m, double z_top_m, const std::string& where, const std::string& key) {
  if (!std::isfinite(z_bottom_m) || !std::isfinite(z_top_m))
    throw InputError(where, key, "height range " + number_text(z_bottom_m) + ".." + number_text(z_top_m) + " is not finite",
                     "finite z_bottom < z_top in metres, or no height range (unbounded)");
  if (!(z_top_m > z_bottom_m))
    throw InputError(where, key, "z_top " + number_text(z_top_m) + " is not above z_bottom " + number_text(z_bottom_m),
                     "z_bottom < z_top in metres");
  o.z_bottom_m = z_bottom_m;
  o.z_top_m = z_top_m;
}

void parse_heights(Obstacle& o, const std::string& text, const std::string& where, const std::string& key) {
  const std::string t = trim(text);
  const size_t c = t.find(',');
  if (c == std::string::npos)
    throw InputError(where, key, "height range '" + t + "' is not 'z_bottom,z_top'", "'... @ z_bottom,z_top' in metres");
  const std::string expected = "'... @ z_bottom,z_top' in metres";
  set_heights(o, parse_height_m(t.substr(0, c), where, key, expected), parse_height_m(t.substr(c + 1), where, key, expected),
              where, key);
}

std::string heights_text(const Obstacle& o) { return number_text(o.z_bottom_m) + "," + number_text(o.z_top_m); }

std::string ring_text(const std::vector<Point2>& ring) {
  std::string s;
  for (size_t k = 0; k < ring.size(); ++k) s += (k ? "; " : "") + number_text(ring[k].x_m) + "," + number_text(ring[k].y_m);
  return s;
}

}  // namespace uwbsim::channel
