/* DS-TWR time of flight; the formula is documented in uwb_dstwr.h. */
#include "uwb_dstwr.h"

#include <stddef.h>

uint64_t uwb_dw_ticks_diff(uint64_t later_ticks, uint64_t earlier_ticks) {
  return (later_ticks - earlier_ticks) & UWB_DW_TICKS_MASK;
}

uint64_t uwb_dw_ticks_add(uint64_t t_ticks, uint64_t delta_ticks) {
  return (t_ticks + delta_ticks) & UWB_DW_TICKS_MASK;
}

static int interval_ok(uint64_t d) { return d > 0u && d < UWB_DSTWR_MAX_INTERVAL_TICKS; }

int uwb_dstwr_tof_ticks(const uwb_dstwr_timestamps_t *ts, float *tof_ticks) {
  if (ts == NULL || tof_ticks == NULL) return UWB_DSTWR_ERR_ARG;
  const uint64_t ra = uwb_dw_ticks_diff(ts->t_rx_answer_ticks, ts->t_tx_poll_ticks);
  const uint64_t da = uwb_dw_ticks_diff(ts->t_tx_final_ticks, ts->t_rx_answer_ticks);
  const uint64_t rb = uwb_dw_ticks_diff(ts->t_rx_final_ticks, ts->t_tx_answer_ticks);
  const uint64_t db = uwb_dw_ticks_diff(ts->t_tx_answer_ticks, ts->t_rx_poll_ticks);
  if (!interval_ok(ra) || !interval_ok(da) || !interval_ok(rb) || !interval_ok(db)) {
    return UWB_DSTWR_ERR_INTERVAL;
  }
  /* A round trip contains the other side's reply: Ra >= Db and Rb >= Da. */
  if (ra < db || rb < da) return UWB_DSTWR_ERR_ORDER;
  /* Each factor < 2^31, so each product < 2^62: exact in int64. */
  const int64_t num = (int64_t)(ra * rb) - (int64_t)(da * db);
  const int64_t den = (int64_t)(ra + rb + da + db);
  *tof_ticks = (float)num / (float)den;
  return UWB_DSTWR_OK;
}

int uwb_dstwr_range_m(const uwb_dstwr_timestamps_t *ts, float antenna_delay_ticks, float *range_m) {
  if (range_m == NULL) return UWB_DSTWR_ERR_ARG;
  float tof_ticks = 0.0f;
  const int rc = uwb_dstwr_tof_ticks(ts, &tof_ticks);
  if (rc != UWB_DSTWR_OK) return rc;
  const float r_m = (tof_ticks - antenna_delay_ticks) * (float)UWB_DW_METERS_PER_TICK;
  if (r_m < -(float)UWB_DSTWR_MAX_NEGATIVE_M) return UWB_DSTWR_ERR_NEGATIVE;
  *range_m = r_m > 0.0f ? r_m : 0.0f;
  return UWB_DSTWR_OK;
}
