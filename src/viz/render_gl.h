// Draws a Scene with legacy fixed-function OpenGL into the current context.
#pragma once
#include "scene.h"

namespace uwbsim::viz {

/// Draws the whole frame (w x h pixels): zone, anchors, paths, links, ellipses, agents, text.
void render(const Scene& s, const Viewport& v);

}  // namespace uwbsim::viz
