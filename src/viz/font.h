// A stroke font: upper-case letters, digits and a little punctuation drawn as line
// segments, so that the window and the screenshots need no font library.
#pragma once
#include <functional>
#include <string>

namespace uwbsim::viz {

/// Calls `segment(x0, y0, x1, y1)` in pixels (y down) for `text` with its top-left at
/// (x, y) and capital height `height_px`. Lower case is drawn as upper case; characters
/// without a glyph are drawn as blanks.
void stroke_text(const std::string& text, double x, double y, double height_px,
                 const std::function<void(double, double, double, double)>& segment);
/// Width in pixels of `text` at capital height `height_px`.
double text_width(const std::string& text, double height_px);
/// True if `c` has a glyph (space counts).
bool has_glyph(char c);

}  // namespace uwbsim::viz
