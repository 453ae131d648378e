#include "font.h"

#include <cctype>
#include <cstring>

namespace uwbsim::viz {
namespace {

// Glyphs on a 4 x 6 grid (x right, y up): polylines of "xy" digit pairs, '|' between polylines.
struct Glyph {
  char c;
  const char* strokes;
};
constexpr Glyph kGlyphs[] = {
    {'0', "00 40 46 06 00|00 46"}, {'1', "15 26 20|10 30"},       {'2', "06 46 43 03 00 40"},
    {'3', "06 46 40 00|03 43"},    {'4', "06 03 43|46 40"},       {'5', "46 06 03 43 40 00"},
    {'6', "46 06 00 40 43 03"},    {'7', "06 46 40"},             {'8', "00 40 46 06 00|03 43"},
    {'9', "40 46 06 03 43"},       {'A', "00 04 26 44 40|03 43"}, {'B', "00 06 36 45 44 33 03|33 42 41 30 00"},
    {'C', "46 06 00 40"},          {'D', "00 06 26 44 42 20 00"}, {'E', "46 06 00 40|03 33"},
    {'F', "46 06 00|03 33"},       {'G', "46 06 00 40 43 23"},    {'H', "00 06|40 46|03 43"},
    {'I', "06 46|00 40|20 26"},    {'J', "46 41 30 10 01"},       {'K', "00 06|46 03 40"},
    {'L', "06 00 40"},             {'M', "00 06 23 46 40"},       {'N', "00 06 40 46"},
    {'O', "00 40 46 06 00"},       {'P', "00 06 46 43 03"},       {'Q', "00 40 46 06 00|22 40"},
    {'R', "00 06 46 43 03 40"},    {'S', "46 06 03 43 40 00"},    {'T', "06 46|20 26"},
    {'U', "06 00 40 46"},          {'V', "06 20 46"},             {'W', "06 10 23 30 46"},
    {'X', "00 46|06 40"},          {'Y', "06 23 46|23 20"},       {'Z', "06 46 00 40"},
    {'.', "10 20 21 11 10"},       {':', "11 21|15 25"},          {'-', "03 43"},
    {'+', "03 43|21 25"},          {'=', "02 42|04 44"},          {'/', "00 46"},
    {'%', "05 15|31 41|00 46"},    {'(', "36 14 12 30"},          {')', "16 34 32 10"},
    {',', "21 10"},                {'_', "00 40"},                {'>', "05 33 01"},
    {'<', "45 13 41"},             {'*', "13 33|22 24|12 34|14 32"}, {'#', "10 16|30 36|02 42|04 44"},
};
constexpr double kAdvance = 6.0;  // grid units per character (glyph 4 wide + 2 spacing)

const char* strokes_of(char c) {
  const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const Glyph& g : kGlyphs)
    if (g.c == u) return g.strokes;
  return nullptr;
}

}  // namespace

bool has_glyph(char c) { return c == ' ' || strokes_of(c) != nullptr; }

double text_width(const std::string& text, double height_px) {
  if (text.empty()) return 0;
  return (static_cast<double>(text.size()) * kAdvance - 2.0) * height_px / 6.0;
}

void stroke_text(const std::string& text, double x, double y, double height_px,
                 const std::function<void(double, double, double, double)>& segment) {
  const double u = height_px / 6.0;
  for (size_t k = 0; k < text.size(); ++k) {
    const char* s = strokes_of(text[k]);
    if (!s) continue;
    const double ox = x + static_cast<double>(k) * kAdvance * u;
    bool have_prev = false;
    double px = 0, py = 0;
    for (const char* q = s; *q; ++q) {
      if (*q == '|') {
        have_prev = false;
      } else if (*q != ' ' && q[1] != '\0') {
        const double gx = ox + (q[0] - '0') * u, gy = y + (6 - (q[1] - '0')) * u;
        if (have_prev) segment(px, py, gx, gy);
        px = gx;
        py = gy;
        have_prev = true;
        ++q;
      }
    }
  }
}

}  // namespace uwbsim::viz
