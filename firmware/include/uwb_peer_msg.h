/* The frame a dynamic anchor sends to complete one DS-TWR exchange with a
 * peer: its DS-TWR timestamps plus its position estimate and covariance
 * (SPEC.md §3.5, §9). Shared by the simulator and the Crazyflie firmware.
 *
 * Exchange (initiator A = the dynamic anchor sending this message, responder B):
 *   A --Poll--> B, B --Answer--> A, A --Final(this message)--> B.
 * A schedules Final as a delayed transmission, so it knows t_tx_final before
 * sending and can put it in the frame. B has its own t_rx_poll, t_tx_answer,
 * t_rx_final and so computes the time of flight (uwb_dstwr.h) and gets A's
 * state in the same frame: three frames per range, no report frame.
 *
 * Wire format v1, explicit little-endian, UWB_PEER_MSG_BYTES = 42 bytes:
 *   off len field
 *    0   1  version/type byte UWB_PEER_MSG_VERSION
 *    1   1  sender_id
 *    2   1  dest_id (responder this Final completes; UWB_PEER_MSG_BROADCAST = none)
 *    3   1  seq (exchange sequence number, same in Poll, Answer, Final)
 *    4   5  t_tx_poll_ticks   (DW1000 40-bit timestamp)
 *    9   5  t_rx_answer_ticks
 *   14   5  t_tx_final_ticks
 *   19   4  x_m    (IEEE-754 binary32)
 *   23   4  y_m
 *   27   4  pxx_m2
 *   31   4  pxy_m2
 *   35   4  pyy_m2
 *   39   1  flags (UWB_PEER_MSG_FLAG_*; other bits must be 0)
 *   40   2  CRC-16/CCITT-FALSE of bytes 0..39
 * With an IEEE 802.15.4 header (at most 21 bytes with 64-bit addresses) and
 * the 2-byte FCS the frame is at most 65 bytes, well within the DW1000's
 * 127-byte standard frame. */
#ifndef UWB_PEER_MSG_H
#define UWB_PEER_MSG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define UWB_PEER_MSG_VERSION 0xC1u
#define UWB_PEER_MSG_BYTES 42u
#define UWB_PEER_MSG_MAX_BYTES UWB_PEER_MSG_BYTES
#define UWB_PEER_MSG_BROADCAST 0xFFu

#define UWB_TICKS_MASK_40 ((uint64_t)0xFFFFFFFFFFull) /* DW1000 system time is 40 bits */

#define UWB_PEER_MSG_FLAG_COV_VALID 0x01u /* covariance fields carry P (CU / CI-CU); else they are 0 */
#define UWB_PEER_MSG_FLAG_POS_VALID 0x02u /* sender's estimator is running; else x/y are not usable */
#define UWB_PEER_MSG_FLAGS_KNOWN (UWB_PEER_MSG_FLAG_COV_VALID | UWB_PEER_MSG_FLAG_POS_VALID)

typedef struct {
  uint8_t sender_id;
  uint8_t dest_id;
  uint8_t seq;
  /* Initiator's DS-TWR timestamps, DW1000 ticks, masked to 40 bits on the wire. */
  uint64_t t_tx_poll_ticks;
  uint64_t t_rx_answer_ticks;
  uint64_t t_tx_final_ticks;
  /* Sender's position estimate and covariance [[pxx, pxy], [pxy, pyy]]. */
  float x_m, y_m;
  float pxx_m2, pxy_m2, pyy_m2;
  uint8_t flags;
} uwb_peer_msg_t;

/* Error codes (all < 0) of encode/decode. */
enum {
  UWB_PEER_MSG_ERR_ARG = -1,       /* NULL pointer */
  UWB_PEER_MSG_ERR_SHORT = -2,     /* buffer shorter than a message (decode) or cap too small (encode) */
  UWB_PEER_MSG_ERR_OVERSIZED = -3, /* decode: more bytes than a message */
  UWB_PEER_MSG_ERR_VERSION = -4,   /* decode: unknown version/type byte */
  UWB_PEER_MSG_ERR_CRC = -5,       /* decode: checksum mismatch */
  UWB_PEER_MSG_ERR_NONFINITE = -6, /* a NaN/Inf float field */
  UWB_PEER_MSG_ERR_FIELD = -7      /* unknown flag bits, or a negative variance with COV_VALID */
};

/* Encode m into buf. Timestamps are masked to 40 bits. Returns the number of
 * bytes written (UWB_PEER_MSG_BYTES) or a UWB_PEER_MSG_ERR_* code; buf is not
 * touched on error. */
int uwb_peer_msg_encode(const uwb_peer_msg_t *m, uint8_t *buf, size_t cap);

/* Decode exactly one message of len bytes. 0 ok, else UWB_PEER_MSG_ERR_*;
 * *out is written only on success. */
int uwb_peer_msg_decode(const uint8_t *buf, size_t len, uwb_peer_msg_t *out);

/* Text for a UWB_PEER_MSG_ERR_* code (or "ok"). */
const char *uwb_peer_msg_strerror(int err);

/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no xorout);
 * "123456789" -> 0x29B1. */
uint16_t uwb_crc16_ccitt(const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* UWB_PEER_MSG_H */
