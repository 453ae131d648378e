/* Scheme step: range + peer message -> estimator distance measurement. */
#include "uwb_range_step.h"

#include <math.h>
#include <stddef.h>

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

  /* Upstream's distance update uses the anchor position and stdDev (R = stdDev^2). */
  out->x = peer->x_m;
  out->y = peer->y_m;
  out->z = self_z_m;
  out->anchorId = peer->sender_id;
  out->distance = (float)meas.z_m;
  out->stdDev = sqrtf((float)meas.r_m2);
  if (meas_out != NULL) *meas_out = meas;
  return UWB_STEP_FUSED;
}
