// Obstacles in the preferences (SPEC 3.6): polygons with a material, as XML
//   <obstacles>
//     <obstacle material="wooden_shelf">x,y; x,y; x,y; x,y; x,y</obstacle>
//   </obstacles>
// Each ring is closed (its last vertex repeats the first), metres. The text forms (--set, the ring
// parser) are core/obstacles_text.h; this XML form is read and written by io/params_file.cpp.
#pragma once
#include <pugixml.hpp>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "core/obstacles_text.h"
#include "uwbsim/params.h"

namespace uwbsim::channel {

/// Parses the children of an <obstacles> element; `where_of(offset)` names file:line.
/// Materials are checked later, against the channel file (Channel's constructor).
std::vector<Obstacle> parse_obstacles(const pugi::xml_node& node, const std::function<std::string(ptrdiff_t)>& where_of);

/// The obstacles as the XML body of <obstacles>.
std::string obstacles_xml(const std::vector<Obstacle>& obstacles, const std::string& indent);

}  // namespace uwbsim::channel
