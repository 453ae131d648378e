// Obstacles in the preferences (SPEC 3.6): polygons with a material, as XML
//   <obstacles>
//     <obstacle material="wooden_shelf">x,y; x,y; x,y; x,y; x,y</obstacle>
//   </obstacles>
// Each ring is closed (its last vertex repeats the first), metres.
#pragma once
#include <pugixml.hpp>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "radio/channel/channel.h"

namespace uwbsim::channel {

/// Parses one closed ring "x,y; x,y; ...". Throws InputError(where, key) when it is
/// open, has fewer than 3 distinct vertices, a bad number or no area.
std::vector<Point2> parse_ring(const std::string& text, const std::string& where, const std::string& key);

/// Parses the children of an <obstacles> element; `where_of(offset)` names file:line.
/// Materials are checked later, against the channel file (Channel's constructor).
std::vector<Obstacle> parse_obstacles(const pugi::xml_node& node, const std::function<std::string(ptrdiff_t)>& where_of);

/// The obstacles as the XML body of <obstacles>.
std::string obstacles_xml(const std::vector<Obstacle>& obstacles, const std::string& indent);

/// Text form, for --set: "material: x,y; ...; x,y | material: ..." (empty = none); the material is what
/// comes before the item's last ':'. A material with '|' has only the XML form, which the saved
/// preferences use (write_resolved_params).
std::vector<Obstacle> parse_obstacles_text(const std::string& text, const std::string& where);
std::string obstacles_text(const std::vector<Obstacle>& obstacles);

}  // namespace uwbsim::channel
