/* Asymmetric double-sided two-way ranging (DS-TWR) from DW1000 timestamps.
 * Plain C11, no hardware includes.
 *
 *   initiator A:  t_tx_poll ........ t_rx_answer ... t_tx_final
 *   responder B:     t_rx_poll ... t_tx_answer ........ t_rx_final
 *   Ra = t_rx_answer - t_tx_poll   (A's round)    Da = t_tx_final - t_rx_answer (A's reply)
 *   Rb = t_rx_final - t_tx_answer  (B's round)    Db = t_tx_answer - t_rx_poll  (B's reply)
 *   ToF = (Ra Rb - Da Db) / (Ra + Rb + Da + Db)
 * The formula cancels the first-order clock offset between A and B, so the
 * two reply delays need not be equal. Every difference is taken modulo 2^40,
 * the DW1000 system time width (it wraps every ~17.2 s). */
#ifndef UWB_DSTWR_H
#define UWB_DSTWR_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* One DW1000 tick is 1 / (128 * 499.2 MHz) = 15.65 ps. */
#define UWB_DW_TICKS_PER_S 63897600000.0
#define UWB_DW_TICKS_PER_US 63897.6
#define UWB_SPEED_OF_LIGHT_M_PER_S 299792458.0
/* c / 63.8976 GHz */
#define UWB_DW_METERS_PER_TICK 0.00469176397861579
#define UWB_DW_TICKS_MASK ((uint64_t)0xFFFFFFFFFFull)

/* Intervals above this (2^31 ticks, 33.6 ms) are stale exchanges; the bound
 * also keeps Ra*Rb and Da*Db inside int64. */
#define UWB_DSTWR_MAX_INTERVAL_TICKS ((uint64_t)1 << 31)
/* Noise may make a very short range slightly negative; beyond -1 m the
 * timestamps are inconsistent. */
#define UWB_DSTWR_MAX_NEGATIVE_M 1.0

typedef struct {
  uint64_t t_tx_poll_ticks, t_rx_answer_ticks, t_tx_final_ticks; /* initiator's clock */
  uint64_t t_rx_poll_ticks, t_tx_answer_ticks, t_rx_final_ticks; /* responder's clock */
} uwb_dstwr_timestamps_t;

enum {
  UWB_DSTWR_OK = 0,
  UWB_DSTWR_ERR_ARG = -1,      /* NULL pointer */
  UWB_DSTWR_ERR_INTERVAL = -2, /* an interval is 0 or longer than UWB_DSTWR_MAX_INTERVAL_TICKS */
  UWB_DSTWR_ERR_ORDER = -3,    /* a round is not longer than the opposite reply */
  UWB_DSTWR_ERR_NEGATIVE = -4  /* range below -UWB_DSTWR_MAX_NEGATIVE_M */
};

/* (later - earlier) modulo 2^40. */
uint64_t uwb_dw_ticks_diff(uint64_t later_ticks, uint64_t earlier_ticks);

/* (t + delta) modulo 2^40. */
uint64_t uwb_dw_ticks_add(uint64_t t_ticks, uint64_t delta_ticks);

/* Time of flight in ticks, antenna delay not removed. 0 ok, else UWB_DSTWR_ERR_*. */
int uwb_dstwr_tof_ticks(const uwb_dstwr_timestamps_t *ts, float *tof_ticks);

/* Range in metres with antenna_delay_ticks (the sum of TX and RX antenna
 * delays on the path) removed; small negative results are clamped to 0.
 * 0 ok, else UWB_DSTWR_ERR_*; *range_m written only on success. */
int uwb_dstwr_range_m(const uwb_dstwr_timestamps_t *ts, float antenna_delay_ticks, float *range_m);

#ifdef __cplusplus
}
#endif

#endif /* UWB_DSTWR_H */
