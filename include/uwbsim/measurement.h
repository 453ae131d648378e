// Measurement models (SPEC 4), one per file under src/estimator/ (mm_<name>.cpp).
// Each model only *forms* the scalar measurement — innovation z - h(x), the
// Jacobian row H over the agent's state and the variance R — and returns it, so
// it can be tested alone (as crazyflie-firmware tests its mm_*.c). The filter's
// one shared scalar update (Ekf::update) applies it; the centralised filter
// places the same row in an agent's block of the joint state.
#pragma once
#include <cstdint>
#include <optional>

#include "uwbsim/ekf.h"

namespace uwbsim {

/// One scalar measurement z = h(x) + v, v ~ N(0, r), linearised at the state it was formed at.
struct ScalarMeasurement {
  double innovation = 0;           // z - h(x)
  Ekf::Row H = Ekf::Row::Zero();   // dh/dx over [px, py, vx, vy, bx, by]
  double r = 0;                    // measurement variance, in the squared unit of z
};

/// TDOA (SPEC 3.5/4): d = |p - a_j| - |p - a_i| (anchor j heard after anchor i), variance sigma^2.
/// 2.5-D (SPEC 3.7): dz_i_m, dz_j_m = tag height - anchor height; the distances are 3-D, H is over (x, y).
/// Empty when the estimate sits on an anchor (gradient undefined).
std::optional<ScalarMeasurement> mm_tdoa(const Ekf::Vec& x, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m,
                                         double d_m, double sigma_m, double dz_i_m = 0.0, double dz_j_m = 0.0);

/// TWR to a dynamic anchor (SPEC 4): z = |p - p_peer| with variance r (from the scheme).
/// Empty when the estimate coincides with the peer's (H undefined).
std::optional<ScalarMeasurement> mm_twr(const Ekf::Vec& x, double peer_x_m, double peer_y_m, double z_m, double r_m2);

/// The TDOA recovery rule of one agent's TDOA stream (ekf_tdoa_recover_sigma, ekf_tdoa_recover_after): a TDOA
/// whose innovation the filter's S puts beyond `sigma` sigmas is rejected while fewer than `after` such have
/// come in a row (an accepted one shortens the run by one: a lost filter still passes the odd pair with a small
/// H); the next is taken as the filter being lost, not the TDOA being wrong: the position covariance widens by
/// beta I so that the innovation sits at `sigma` (tdoa_widen_to), and the update is made. A gate (gate_sigma),
/// which must be wider, still rejects first. sigma = 0: off, every bit as without it.
struct TdoaRecovery {
  double sigma = 0;      // the bound [sigma of S]; 0 = off
  int after = 0;         // TDOAs beyond it rejected in a row before the filter is widened
  int run = 0;           // the current run of rejections (mutable)
  int64_t rejected = 0;  // TDOAs rejected by the rule
  int64_t widened = 0;   // updates made after a widening
};

/// Forms and applies a TDOA update (rejected when the model is undefined or gated out). iterations > 1: the
/// iterated EKF (Bell & Cathey 1993, Gauss-Newton on the update's MAP): h is relinearised about the last
/// iterate and the update applied once from the prior with the last H; the gate tests the first innovation.
/// iterations = 1 is the plain update bit for bit. With the filter's consider states on (Ekf::set_consider) and
/// the pair's anchor indices given, the pair's persistent errors enter S and the gain (Ekf::update_consider).
/// With `recovery` given and on (docs/errors.md, "The n = 2 lock-out, recovered"): see TdoaRecovery.
UpdateOutcome mm_tdoa_update(Ekf& ekf, double ai_x_m, double ai_y_m, double aj_x_m, double aj_y_m, double d_m,
                             double sigma_m, double gate_sigma, double dz_i_m = 0.0, double dz_j_m = 0.0,
                             int iterations = 1, int anchor_i = -1, int anchor_j = -1, TdoaRecovery* recovery = nullptr);

/// The widening of the recovery rule: beta >= 0 such that nu^2 = sigma^2 (s + beta |H_p|^2), s the update's
/// predicted variance (H P H^T + R, with the consider terms when told) and H_p = H over (px, py);
/// 0 when nu already sits within sigma, sigma <= 0 or H_p = 0.
double tdoa_widen_to(double innovation, double s, const Ekf::Row& H, double recover_sigma);

/// scheme=ci (split covariance intersection, uwb_ci_omega in firmware/include/uwb_scheme.h): turns m (a TWR row
/// with m.r = var_fresh + S(P_j), var_fresh the TWR noise fresh to this range) into the Kalman form of the
/// intersection of the filter (P) with the range: m.r becomes omega (var_fresh + S(P_j) / (1 - omega)); after
/// the update is applied, P must be inflated by 1 / omega. Returns omega in (0, 1] (the one that minimises det P+),
/// or empty when no omega shrinks det P (the range is not fused).
std::optional<double> mm_twr_ci(const Ekf& ekf, ScalarMeasurement& m, double var_fresh_m2);

/// Forms and applies a TWR update.
UpdateOutcome mm_twr_update(Ekf& ekf, double peer_x_m, double peer_y_m, double z_m, double r_m2, double gate_sigma);

/// Optical flow (Flowdeck v2, issue 15) on one axis (0 = x, 1 = y): `counts` accumulated over frame_s at the
/// ToF height z (sigma_height_m its noise); h = C N/(theta z) frame_s v_axis. Empty below the sensor's 80 mm.
std::optional<ScalarMeasurement> mm_flow(const Ekf::Vec& x, int axis, double counts, double frame_s, double height_m,
                                         double sigma_counts, double sigma_height_m);

/// Forms and applies one axis' flow update.
UpdateOutcome mm_flow_update(Ekf& ekf, int axis, double counts, double frame_s, double height_m, double sigma_counts,
                             double sigma_height_m, double gate_sigma);

}  // namespace uwbsim
