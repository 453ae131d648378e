// The text forms of the obstacle preference (SPEC 3.6), which the preference table parses: a closed
// ring "x,y; x,y; ...; x,y" (metres, the last vertex repeating the first) and the --set form
// "material: ring | material: ring". The XML form is radio/channel/obstacles.h.
#pragma once
#include <string>
#include <vector>

#include "uwbsim/params.h"

namespace uwbsim::channel {

/// Parses one closed ring "x,y; x,y; ...". Throws InputError(where, key) when it is
/// open, has fewer than 3 distinct vertices, a bad number or no area.
std::vector<Point2> parse_ring(const std::string& text, const std::string& where, const std::string& key);

/// A ring as text, each number the shortest that reads back the same.
std::string ring_text(const std::vector<Point2>& ring);

/// A number as text, the shortest that reads back the same.
std::string number_text(double v);
/// One height (m) of an obstacle's range: a number, inf and nan included (set_heights refuses those);
/// InputError(where, key, ..., expected) when the text is not a number at all.
double parse_height_m(const std::string& text, const std::string& where, const std::string& key,
                      const std::string& expected);

/// Sets o's height range (issue 19: a vertical prism from z_bottom to z_top, metres). Throws
/// InputError(where, key) unless both are finite and z_top > z_bottom.
void set_heights(Obstacle& o, double z_bottom_m, double z_top_m, const std::string& where, const std::string& key);
/// Parses a height "z_bottom,z_top" (the text form's part after '@') into o; InputError(where, key) if bad.
void parse_heights(Obstacle& o, const std::string& text, const std::string& where, const std::string& key);
/// "z_bottom,z_top" of a bounded obstacle, each number the shortest that reads back the same.
std::string heights_text(const Obstacle& o);

/// Text form, for --set: "material: x,y; ...; x,y | material: ... @ z_bottom,z_top" (empty = none); the
/// material is what comes before the item's last ':', an optional height range after its last '@'
/// (without one the obstacle is unbounded in height, the 2-D test). A material with '|' has only the XML form, which the saved
/// preferences use (write_resolved_params).
std::vector<Obstacle> parse_obstacles_text(const std::string& text, const std::string& where);
std::string obstacles_text(const std::vector<Obstacle>& obstacles);

}  // namespace uwbsim::channel
