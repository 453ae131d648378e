// Small geometry helpers for the hot paths.
#pragma once
#include <cmath>

namespace uwbsim {

/// |(dx, dy)|: a plain square root, several times cheaper than std::hypot; room-scale
/// distances cannot overflow.
inline double distance_m(double dx_m, double dy_m) { return std::sqrt(dx_m * dx_m + dy_m * dy_m); }

}  // namespace uwbsim
