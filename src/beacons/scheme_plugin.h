// Adapter from the shared C scheme code (firmware/include/uwb_scheme.h, the
// same code the Crazyflie runs) to the simulator's SchemeFn. Each scheme
// plug-in folder (simple/, cu/, cicu/) registers one of these.
#pragma once
#include "uwb_scheme.h"
#include <utility>

#include "uwbsim/plugins.h"

namespace uwbsim {

inline SchemeFn make_scheme_fn(uwb_scheme_t scheme) {
  return [scheme](const RangeInput& in, double& z_m, double& r_m2) {
    const uwb_pos_estimate_t self{in.self_x_m, in.self_y_m, in.self_pxx, in.self_pxy, in.self_pyy};
    const uwb_pos_estimate_t peer{in.peer_x_m, in.peer_y_m, in.peer_pxx, in.peer_pxy, in.peer_pyy};
    uwb_range_meas_t out{};
    if (uwb_scheme_range_meas(scheme, in.range_m, in.sigma_twr_m, &self, &peer, &out) != UWB_SCHEME_OK) return false;
    z_m = out.z_m;
    r_m2 = out.r_m2;
    return true;
  };
}

/// Registers one of the shared C schemes' (z, R), under its own name or under `name` (a plug-in that fuses them
/// differently, e.g. ci); `peer_covariance`: its peer message carries the 2x2 covariance. Returns the entry.
inline SchemePlugin& register_scheme(PluginRegistry& r, uwb_scheme_t scheme, bool peer_covariance, const char* what,
                                     const char* name = nullptr) {
  SchemePlugin s;
  s.name = name ? name : uwb_scheme_name(scheme);
  s.what = what;
  s.peer_covariance = peer_covariance;
  s.range_update = make_scheme_fn(scheme);
  SchemePlugin& slot = r.schemes[s.name];
  slot = std::move(s);
  return slot;
}

}  // namespace uwbsim
