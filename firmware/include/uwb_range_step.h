/* The scheme step: one DS-TWR range from a peer plus the peer's Final
 * message -> the distance measurement upstream's estimator takes
 * (distanceMeasurement_t: anchor position, distance, stdDev = sqrt(R)),
 * through the shared scheme code (uwb_scheme.h, SPEC §5). */
#ifndef UWB_RANGE_STEP_H
#define UWB_RANGE_STEP_H

#include <stdbool.h>

#include "stabilizer_types.h"
#include "uwb_pairwise.h"
#include "uwb_peer_msg.h"
#include "uwb_scheme.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  UWB_STEP_FUSED = 0,        /* *out is ready for estimatorEnqueueDistance */
  UWB_STEP_SCHEME_OFF = 1,   /* range logged, not fused */
  UWB_STEP_NO_OWN_EST = 2,   /* receiver has no position estimate */
  UWB_STEP_NO_PEER_POS = 3,  /* peer's estimate flagged invalid */
  UWB_STEP_NO_PEER_COV = 4,  /* CU / CI-CU need the peer's covariance, not sent */
  UWB_STEP_SCHEME_SKIP = 5,  /* the scheme refused the inputs; see *scheme_status */
  UWB_STEP_NOT_FINITE = 6,   /* z or R not finite (e.g. sigma 2e37: R overflows a float): never fused */
  UWB_STEP_CI_NO_OMEGA = 7   /* ci: no omega shrinks det P (uwb_ci_omega returned 0): not fused */
} uwb_step_result_t;

/* Never returns FUSED with a non-finite distance or stdDev, or stdDev <= 0.
 * self == NULL means "no own estimate". self_z_m becomes the anchor's z: the
 * peer message is 2-D, so peers are assumed to fly at the receiver's height.
 * meas_out (optional) receives z and R when fused. */
uwb_step_result_t uwb_range_step(uwb_scheme_t scheme, float range_m, float sigma_twr_m,
                                 const uwb_pos_estimate_t *self, float self_z_m, const uwb_peer_msg_t *peer,
                                 distanceMeasurement_t *out, uwb_range_meas_t *meas_out,
                                 uwb_scheme_status_t *scheme_status);

/* Split covariance intersection of the drone's filter with the range
 * (uwbB.scheme 5, the simulator's scheme ci; docs/ranging.md, "A consistent
 * scheme for broadcast"): CU's (z, R) of uwb_range_step, then
 *   s = u^T P_pos u (u = (p_hat - x_j)/|p_hat - x_j|, upstream's row at the
 *       read: the anchor's z is the own z, so the 9-state h P h^T is this),
 *   omega = uwb_ci_omega(UWB_CI_N_STATES, s, sigma^2, R - sigma^2),
 *   stdDev^2 = omega (sigma^2 + (R - sigma^2) / (1 - omega)),
 *   *cov_scale = 1 / omega (the estimator scales its whole P by it after the
 *   update: MeasurementTypeDistanceScaled, firmware/patches).
 * The determinant is minimised over the nine states upstream's P has, because
 * P / omega inflates all nine (firmware/README.md, "ci on the drone").
 * CI_NO_OMEGA when no omega shrinks det P (counted as a skip); otherwise as
 * uwb_range_step (FUSED: finite stdDev > 0, 1 <= *cov_scale finite). */
#define UWB_CI_N_STATES 9
uwb_step_result_t uwb_range_step_ci(float range_m, float sigma_twr_m, const uwb_pos_estimate_t *self, float self_z_m,
                                    const uwb_peer_msg_t *peer, distanceMeasurement_t *out, uwb_range_meas_t *meas_out,
                                    float *cov_scale);

/* Pairwise hand-off: the own half of a joint range update (uwb_pw_respond /
 * uwb_pw_finish, computed on the 6-state prior of uwb_pw_prior_from_estimate)
 * as the distance measurement that makes upstream's scalar distance update
 * (kalmanCoreUpdateWithDistance: h = (p - a)/|p - a|, innovation
 * d - |p - a|, R = stdDev^2) give the same own-position correction and
 * covariance. Derivation (firmware/README.md, "Pairwise on the drone"): with
 * c = Cov(e_pos, nu) = P_pos h_pos and S = h^T P h + r, let m = |h_pos| and
 * e = h_pos / m. Anchor a = p_hat - L e (z = own z), so upstream's row is e;
 *   distance = L + nu / m,  stdDev^2 = r / m^2
 * give K_up = P_pos e / (e^T P_pos e + r/m^2) = m c / S and K_up (nu/m) =
 * c nu / S, P_pos - K_up e^T P_pos = P_pos - c c^T / S: the joint filter's
 * own marginal (Luft 2018, relative update). Any L > 0 gives this update;
 * L = UWB_PW_HANDOFF_LEVER_M + |nu/m| keeps the distance positive.
 * NOT_FINITE if a value is not finite or stdDev <= 0 (or stdDev^2 overflows);
 * SCHEME_OFF if h_pos = 0 (the update changes nothing here, nothing to send);
 * SCHEME_SKIP if the scalar touches the velocity or bias states (it cannot
 * with this prior). */
#define UWB_PW_HANDOFF_LEVER_M 10.0f
uwb_step_result_t uwb_range_step_pairwise(const uwb_pw_scalar_t *u, const uwb_pos_estimate_t *self, float self_z_m,
                                          uint8_t peer_id, distanceMeasurement_t *out, uwb_range_meas_t *meas_out);

/* The prior handed to the pairwise scheme: x = [p_hat, 0, 0, 0, 0], P =
 * blockdiag(P_pos, v I_4). Upstream exposes only the xy position block
 * (firmware/patches/0001-*), so the factors see no position-velocity
 * correlation: their velocity/bias rows stay exactly 0 and v (placeholder,
 * UWB_PW_PLACEHOLDER_VAR_M2) never enters a result; it only keeps P positive
 * definite for the scheme's Cholesky solve. */
#define UWB_PW_PLACEHOLDER_VAR_M2 1.0f
void uwb_pw_prior_from_estimate(const uwb_pos_estimate_t *e, uwb_real x[UWB_PW_N], uwb_real P[UWB_PW_NN]);

#ifdef __cplusplus
}
#endif

#endif /* UWB_RANGE_STEP_H */
