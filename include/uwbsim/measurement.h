// Measurement models (SPEC 4), one per file under src/estimator/: each forms
// h(x), H and R and calls the EKF's shared scalar update.
#pragma once
#include "uwbsim/ekf.h"

namespace uwbsim {

/// TDOA: d = |p - a_j| - |p - a_i| (anchor j heard after anchor i).
UpdateOutcome mm_tdoa_update(Ekf& ekf, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m, double d_m,
                             double sigma_m, double gate_sigma);

/// TWR to a dynamic anchor: z = |p - p_peer| with variance r (from the scheme).
/// Rejected when the estimate coincides with the peer's (H undefined).
UpdateOutcome mm_twr_update(Ekf& ekf, double peer_x_m, double peer_y_m, double z_m, double r_m2, double gate_sigma);

}  // namespace uwbsim
