// Pairwise scheme (SPEC 5.2; Luft, Schubert, Roumeliotis, Burgard 2018): each agent keeps a factor of
// its cross-covariance with every peer; both ends of an exchange update with the same range as one
// joint EKF update, and the factors toward the other peers are corrected locally. The math is the
// shared C code (firmware/src/schemes/uwb_pairwise.c); the agent's estimator drives it
// (pairwise_link.* beside this file; src/estimators/uwbsim/ calls it).
#include <utility>

#include "uwbsim/plugins.h"

namespace uwbsim {
void uwbsim_register_beacon_pairwise(PluginRegistry& r) {
  SchemePlugin s;
  s.name = "pairwise";
  s.what = "dynamic anchor, pairwise cross-covariance factors, both ends update (Luft et al. 2018)";
  s.peer_covariance = true;
  s.cross_covariance = true;
  // Not used: the exchange goes through the agent's pairwise link, never through (z, R).
  s.range_update = [](const RangeInput&, double&, double&) { return false; };
  r.schemes[s.name] = std::move(s);
}
}  // namespace uwbsim
