// The XML form of the obstacle preference (<obstacles> children); the text forms and the ring
// parser are core/obstacles_text.h.
#include "radio/channel/obstacles.h"

#include <cmath>

#include "core/text.h"
#include "uwbsim/error.h"

namespace uwbsim::channel {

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
      if (std::string(a.name()) != "material" && std::string(a.name()) != "z_bottom" && std::string(a.name()) != "z_top")
        throw InputError(where, a.name(), "unknown attribute of <obstacle>", "material=\"...\" and optionally z_bottom=\"m\" z_top=\"m\"");
    Obstacle o;
    o.material = trim(n.attribute("material").value());
    if (o.material.empty()) throw InputError(where, "material", "obstacle without a material", "material=\"name\"");
    o.ring = parse_ring(n.text().as_string(), where, "obstacle");
    // Issue 19: a vertical prism when both heights are given (neither: unbounded, the 2-D test).
    const pugi::xml_attribute zb = n.attribute("z_bottom"), zt = n.attribute("z_top");
    if (zb || zt) {
      if (!zb || !zt)
        throw InputError(where, zb ? "z_top" : "z_bottom", "only one end of the height range given",
                         "both z_bottom=\"m\" and z_top=\"m\", or neither (unbounded)");
      const double b = parse_height_m(zb.value(), where, "z_bottom", "a height in metres"),
                   t = parse_height_m(zt.value(), where, "z_top", "a height in metres");
      set_heights(o, b, t, where, std::isfinite(b) ? "z_top" : "z_bottom");
    }
    o.where = where;
    out.push_back(std::move(o));
  }
  return out;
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
    s += indent + "<obstacle material=\"" + attr(o.material) + "\"";
    if (o.bounded()) s += " z_bottom=\"" + number_text(o.z_bottom_m) + "\" z_top=\"" + number_text(o.z_top_m) + "\"";
    s += ">";
    s += ring_text(o.ring);
    s += "</obstacle>\n";
  }
  return s;
}

}  // namespace uwbsim::channel
