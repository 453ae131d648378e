// Split covariance intersection (docs/ranging.md, "A consistent scheme for broadcast"): CU's (z, R), fused as the
// intersection of the filter with the range (uwb_ci_omega, mm_twr_ci), the TWR noise as the range's only part
// known independent: consistent whatever the correlation between the two estimates, at the price of inflating P
// by 1 / omega at every fused range.
#include "../scheme_plugin.h"

namespace uwbsim {
void uwbsim_register_beacon_ci(PluginRegistry& r) {
  register_scheme(r, UWB_SCHEME_CU, /*peer_covariance=*/true,
                  "dynamic anchor, split covariance intersection of the whole filter with the range (consistent for any "
                  "correlation)",
                  "ci")
      .covariance_intersection = true;
}
}  // namespace uwbsim
