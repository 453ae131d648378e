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

/// Text form, for --set: "material: x,y; ...; x,y | material: ..." (empty = none); the material is what
/// comes before the item's last ':'. A material with '|' has only the XML form, which the saved
/// preferences use (write_resolved_params).
std::vector<Obstacle> parse_obstacles_text(const std::string& text, const std::string& where);
std::string obstacles_text(const std::vector<Obstacle>& obstacles);

}  // namespace uwbsim::channel
