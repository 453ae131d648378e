/* Scheme step: range + peer message -> estimator distance measurement. */
#include "uwb_range_step.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

uwb_step_result_t uwb_range_step(uwb_scheme_t scheme, float range_m, float sigma_twr_m,
                                 const uwb_pos_estimate_t *self, float self_z_m, const uwb_peer_msg_t *peer,
                                 distanceMeasurement_t *out, uwb_range_meas_t *meas_out,
                                 uwb_scheme_status_t *scheme_status) {
  if (scheme_status != NULL) *scheme_status = UWB_SCHEME_OK;
  if (scheme == UWB_SCHEME_OFF) return UWB_STEP_SCHEME_OFF;
  if (self == NULL) return UWB_STEP_NO_OWN_EST;
  if (peer == NULL || out == NULL || !(peer->flags & UWB_PEER_MSG_FLAG_POS_VALID)) return UWB_STEP_NO_PEER_POS;
  const bool needs_cov = scheme == UWB_SCHEME_CU || scheme == UWB_SCHEME_CICU;
  if (needs_cov && !(peer->flags & UWB_PEER_MSG_FLAG_COV_VALID)) return UWB_STEP_NO_PEER_COV;

  const uwb_pos_estimate_t peer_est = {
      .x_m = (uwb_real)peer->x_m,
      .y_m = (uwb_real)peer->y_m,
      .pxx_m2 = (uwb_real)peer->pxx_m2,
      .pxy_m2 = (uwb_real)peer->pxy_m2,
      .pyy_m2 = (uwb_real)peer->pyy_m2,
  };
  uwb_range_meas_t meas;
  const uwb_scheme_status_t st =
      uwb_scheme_range_meas(scheme, (uwb_real)range_m, (uwb_real)sigma_twr_m, self, &peer_est, &meas);
  if (scheme_status != NULL) *scheme_status = st;
  if (st != UWB_SCHEME_OK) return UWB_STEP_SCHEME_SKIP;

  /* Upstream's distance update uses the anchor position and stdDev (R = stdDev^2).
   * The float values handed over must be finite: R can overflow the float
   * even where the scheme's uwb_real (double on the host) did not. */
  const float distance_m = (float)meas.z_m;
  const float std_dev_m = sqrtf((float)meas.r_m2);
  if (!isfinite(meas.z_m) || !isfinite(meas.r_m2) || !isfinite(distance_m) || !isfinite(std_dev_m) ||
      !(std_dev_m > 0.0f)) {
    return UWB_STEP_NOT_FINITE;
  }
  out->x = peer->x_m;
  out->y = peer->y_m;
  out->z = self_z_m;
  out->anchorId = peer->sender_id;
  out->distance = distance_m;
  out->stdDev = std_dev_m;
  if (meas_out != NULL) *meas_out = meas;
  return UWB_STEP_FUSED;
}

uwb_step_result_t uwb_range_step_ci(float range_m, float sigma_twr_m, const uwb_pos_estimate_t *self, float self_z_m,
                                    const uwb_peer_msg_t *peer, distanceMeasurement_t *out, uwb_range_meas_t *meas_out,
                                    float *cov_scale) {
  uwb_range_meas_t meas;
  const uwb_step_result_t r =
      uwb_range_step(UWB_SCHEME_CU, range_m, sigma_twr_m, self, self_z_m, peer, out, &meas, NULL);
  if (r != UWB_STEP_FUSED) return r;
  /* s = S(P_self) along u as CU took it (uwb_scheme.c: not coincident, so d > 0) */
  const uwb_real dx = self->x_m - (uwb_real)peer->x_m, dy = self->y_m - (uwb_real)peer->y_m;
  const uwb_real s_m2 = uwb_directional_variance(self->pxx_m2, self->pxy_m2, self->pyy_m2, dx, dy) / (dx * dx + dy * dy);
  /* omega in [1e-6, 1], so 1 / omega is finite */
  const uwb_real w = uwb_ci_range_var(UWB_CI_N_STATES, s_m2, (uwb_real)sigma_twr_m * (uwb_real)sigma_twr_m, &meas.r_m2);
  if (!(w > (uwb_real)0)) return UWB_STEP_CI_NO_OMEGA;
  const float std_dev_m = sqrtf((float)meas.r_m2);
  if (!(std_dev_m > 0.0f) || isinf(std_dev_m)) return UWB_STEP_NOT_FINITE; /* NaN fails the first */
  out->stdDev = std_dev_m;
  *cov_scale = (float)((uwb_real)1 / w);
  if (meas_out != NULL) *meas_out = meas;
  return UWB_STEP_FUSED;
}

void uwb_pw_prior_from_estimate(const uwb_pos_estimate_t *e, uwb_real x[UWB_PW_N], uwb_real P[UWB_PW_NN]) {
  memset(x, 0, sizeof(uwb_real) * UWB_PW_N);
  memset(P, 0, sizeof(uwb_real) * UWB_PW_NN);
  x[0] = e->x_m;
  x[1] = e->y_m;
  P[0] = e->pxx_m2;
  P[1] = P[UWB_PW_N] = e->pxy_m2;
  P[UWB_PW_N + 1] = e->pyy_m2;
  for (int k = 2; k < UWB_PW_N; k++) P[k * UWB_PW_N + k] = (uwb_real)UWB_PW_PLACEHOLDER_VAR_M2;
}

uwb_step_result_t uwb_range_step_pairwise(const uwb_pw_scalar_t *u, const uwb_pos_estimate_t *self, float self_z_m,
                                          uint8_t peer_id, distanceMeasurement_t *out, uwb_range_meas_t *meas_out) {
  if (self == NULL) return UWB_STEP_NO_OWN_EST;
  if (u == NULL || out == NULL) return UWB_STEP_SCHEME_SKIP;
  /* h = P^{-1} c (uwb_pairwise.h); with a block-diagonal prior and zero
   * velocity rows in the factors, c and so h are 0 beyond the position. */
  for (int k = 2; k < UWB_PW_N; k++) {
    if (u->h[k] != (uwb_real)0) return UWB_STEP_SCHEME_SKIP;
  }
  /* m = |h_pos|, e = h_pos / m (README derivation) */
  const float hx = (float)u->h[0], hy = (float)u->h[1];
  const float m = sqrtf(hx * hx + hy * hy);
  if (!isfinite(m)) return UWB_STEP_NOT_FINITE;
  if (m == 0.0f) return UWB_STEP_SCHEME_OFF; /* c_pos = 0: the update changes nothing here */
  const float ex = hx / m, ey = hy / m;
  /* distance = L + nu / m, stdDev = sqrt(r) / m; L grows with |nu / m| so
   * the distance stays positive (any L gives the same update) */
  const float innov_m = (float)u->innovation / m;
  const float lever_m = UWB_PW_HANDOFF_LEVER_M + fabsf(innov_m);
  const float distance_m = lever_m + innov_m;
  const float std_dev_m = sqrtf((float)u->r) / m;
  if (!isfinite(innov_m) || !isfinite(distance_m) || !isfinite(std_dev_m) || !(std_dev_m > 0.0f) ||
      !isfinite(std_dev_m * std_dev_m)) {
    return UWB_STEP_NOT_FINITE;
  }
  /* a = p_hat - L e: upstream's h = (p_hat - a)/|p_hat - a| = e, at the receiver's height */
  out->x = (float)self->x_m - lever_m * ex;
  out->y = (float)self->y_m - lever_m * ey;
  out->z = self_z_m;
  out->anchorId = peer_id;
  out->distance = distance_m;
  out->stdDev = std_dev_m;
  if (meas_out != NULL) {
    meas_out->z_m = (uwb_real)distance_m;
    meas_out->r_m2 = (uwb_real)(std_dev_m * std_dev_m);
  }
  return UWB_STEP_FUSED;
}
