// Parser of the obstacle polygons: rejected at the edge with file, line and key,
// so the channel model can trust its rings.
#include "radio/channel/obstacles.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "uwbsim/error.h"

namespace uwbsim::channel {

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

double number(const std::string& text, const std::string& where, const std::string& key) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw InputError(where, key, "'" + text + "' is not a number", "'x,y' pairs in metres separated by ';'");
  return v;
}

std::string fmt(double v) {
  char buf[40];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace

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
    throw InputError(where, key, "open polygon (last vertex " + fmt(l.x_m) + "," + fmt(l.y_m) + " is not the first " +
                                     fmt(f.x_m) + "," + fmt(f.y_m) + ")",
                     "a closed polygon: the first vertex repeated at the end");
  double area2 = 0.0;  // shoelace
  for (size_t k = 0; k + 1 < ring.size(); ++k) area2 += ring[k].x_m * ring[k + 1].y_m - ring[k + 1].x_m * ring[k].y_m;
  if (std::fabs(area2) < 1e-12) throw InputError(where, key, "polygon has no area", "at least 3 non-collinear vertices");
  return ring;
}

std::vector<Obstacle> parse_obstacles(const pugi::xml_node& node, const std::function<std::string(ptrdiff_t)>& where_of) {
  std::vector<Obstacle> out;
  for (pugi::xml_node n = node.first_child(); n; n = n.next_sibling()) {
    if (n.type() == pugi::node_pcdata && !trim(n.value()).empty())
      throw InputError(where_of(n.offset_debug()), "obstacles", "text outside an <obstacle>",
                       "<obstacle material=\"...\">x,y; ...</obstacle> elements");
    if (n.type() != pugi::node_element) continue;
    const std::string where = where_of(n.offset_debug());
    if (std::string(n.name()) != "obstacle")
      throw InputError(where, n.name(), "unknown element in <obstacles>", "<obstacle material=\"...\">x,y; ...</obstacle>");
    for (const pugi::xml_attribute& a : n.attributes())
      if (std::string(a.name()) != "material")
        throw InputError(where, a.name(), "unknown attribute of <obstacle>", "material=\"...\" only");
    Obstacle o;
    o.material = trim(n.attribute("material").value());
    if (o.material.empty()) throw InputError(where, "material", "obstacle without a material", "material=\"name\"");
    o.ring = parse_ring(n.text().as_string(), where, "obstacle");
    o.where = where;
    out.push_back(std::move(o));
  }
  return out;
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
    o.ring = parse_ring(item.substr(colon + 1), where, "obstacles");
    o.where = where;
    out.push_back(std::move(o));
  }
  return out;
}

std::string obstacles_text(const std::vector<Obstacle>& obstacles) {
  std::string s;
  for (const Obstacle& o : obstacles) {
    if (!s.empty()) s += " | ";
    s += o.material + ":";
    for (size_t k = 0; k < o.ring.size(); ++k) s += (k ? "; " : " ") + fmt(o.ring[k].x_m) + "," + fmt(o.ring[k].y_m);
  }
  return s;
}

std::string obstacles_xml(const std::vector<Obstacle>& obstacles, const std::string& indent) {
  // The attribute escaped so any material reads back the same (XML normalises raw blanks in attributes).
  auto attr = [](const std::string& v) {
    std::string o;
    for (char c : v) {
      if (c == '&') o += "&amp;";
      else if (c == '<') o += "&lt;";
      else if (c == '>') o += "&gt;";
      else if (c == '"') o += "&quot;";
      else if (c == '\t') o += "&#9;";
      else if (c == '\n') o += "&#10;";
      else if (c == '\r') o += "&#13;";
      else o += c;
    }
    return o;
  };
  std::string s;
  for (const Obstacle& o : obstacles) {
    s += indent + "<obstacle material=\"" + attr(o.material) + "\">";
    for (size_t k = 0; k < o.ring.size(); ++k) s += (k ? "; " : "") + fmt(o.ring[k].x_m) + "," + fmt(o.ring[k].y_m);
    s += "</obstacle>\n";
  }
  return s;
}

}  // namespace uwbsim::channel
