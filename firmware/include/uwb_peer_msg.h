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
 * Wire version 3 (issue 24), shared by every peer frame (Poll, Answer,
 * Answer-PW in uwb_twr_frames.h; Final, REQ_A, REQ_B, Report here):
 *   header: 0 type (kind and version) | 1 sender_id | 2 dest_id | 3 seq
 *   body    (below)
 *   trailer (uwb_auth.h): 4-byte frame counter, 8-byte SipHash-2-4 tag over
 *           counter, reply binding and header + body; it replaced the CRC-16.
 * Encoders write header + body (the *_BYTES sizes) and return their length,
 * uwb_auth_seal appends the trailer (*_FRAME_BYTES on air); decoders take the
 * body length uwb_auth_open returned. Frames of version 1/2 (types 0xA1..0xA3,
 * 0xC1..0xC3) are refused with UWB_PEER_MSG_ERR_OLD_VERSION.
 *
 * The DS-TWR timestamps (8 bytes, UWB_TS_BYTES): the initiator's
 * Ra = t_rx_answer - t_tx_poll and Da = t_tx_final - t_rx_answer (mod 2^40)
 * as u32 each (< 2^32 ticks = 67 ms; the exchange has Ra < 2.5 ms and
 * Da = 1.5 ms). DS-TWR needs only these differences, so the decoder returns
 * the stamps relative to the Poll's departure (t_tx_poll = 0, t_rx_answer =
 * Ra, t_tx_final = Ra + Da) and the range is the same to the tick. 7 bytes
 * less than three absolute 40-bit stamps: that is what lets REQ_B keep its 96
 * bytes of factor and 8-bit ids with the 12-byte trailer in one frame.
 *
 * Final (type 0xC4, UWB_PEER_MSG_BYTES = 33, on air 45; 42 before), little-endian:
 *   off len field
 *    0   4  header
 *    4   8  timestamps
 *   12   4  x_m    (IEEE-754 binary32)
 *   16   4  y_m
 *   20   4  pxx_m2
 *   24   4  pxy_m2
 *   28   4  pyy_m2
 *   32   1  flags (UWB_PEER_MSG_FLAG_*; other bits must be 0) */
#ifndef UWB_PEER_MSG_H
#define UWB_PEER_MSG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define UWB_PEER_MSG_VERSION 0xC4u /* the Final's type byte, wire version 3 (0xC1 was version 1) */
#define UWB_PEER_MSG_BYTES 33u
#define UWB_PEER_MSG_MAX_BYTES UWB_PEER_MSG_BYTES /* the Final; pairwise frames: UWB_PW_*_BYTES below */
#define UWB_FRAME_HDR_BYTES 4u
#define UWB_TS_BYTES 8u
#define UWB_TS_DELTA_MAX 0xFFFFFFFFull /* largest Ra, Da the timestamps carry (ticks) */
/* On air, with the authentication trailer (uwb_auth.h: 12 bytes) */
#define UWB_PEER_MSG_FRAME_BYTES (UWB_PEER_MSG_BYTES + 12u)
#define UWB_DW1000_MAX_PAYLOAD 125u /* 127-byte standard frame minus the 2-byte FCS */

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
  UWB_PEER_MSG_ERR_FIELD = -7,     /* unknown flag bits, a negative variance with COV_VALID, Ra or Da too long */
  /* -8 UWB_PEER_MSG_ERR_KIND below */
  UWB_PEER_MSG_ERR_OLD_VERSION = -9, /* decode: a frame of wire version 1 or 2 (before authentication) */
  UWB_PEER_MSG_ERR_IMPLAUSIBLE = -10 /* sender = destination, or uwb_plausible_* refused the contents */
};

/* True for the type bytes of wire versions 1 and 2 (0xA1..0xA3, 0xC1..0xC3). */
int uwb_frame_type_is_old(uint8_t type);

/* Encode m into buf (header + body, no trailer). Timestamps are masked to 40
 * bits; Ra or Da beyond UWB_TS_DELTA_MAX is FIELD. Returns the number of
 * bytes written (UWB_PEER_MSG_BYTES) or a UWB_PEER_MSG_ERR_* code; buf is not
 * touched on error. */
int uwb_peer_msg_encode(const uwb_peer_msg_t *m, uint8_t *buf, size_t cap);

/* Decode exactly one message body of len bytes (authenticated first). 0 ok,
 * else UWB_PEER_MSG_ERR_*; *out is written only on success. */
int uwb_peer_msg_decode(const uint8_t *buf, size_t len, uwb_peer_msg_t *out);

/* ---- The pairwise scheme's exchange (uwb_pairwise.h) ----
 * Luft et al. 2018 need, per exchange, the requester's position, its
 * covariance columns of the position and its full 6x6 cross-covariance factor
 * toward the responder (36 floats = 144 bytes alone), and a report back so
 * both ends update. That does not fit one 127-byte frame, so it rides on the
 * two frames the DS-TWR requester sends anyway (Poll + REQ_A, Final = REQ_B)
 * plus a fourth frame, the responder's Report (DW1000 standard frames, raw,
 * no long-frame mode). Header: the common 4 bytes (type, sender, dest, seq); then
 *   REQ_A  (type 0xC5, 106 B, on air 118): flags, then the "tail" (101 B):
 *                   gen, x, y, the sender's covariance column block
 *                   P[:, (x, y)] as pxx, pxy, pyy, P[2..5][x], P[2..5][y]
 *                   (11 floats), rows 0..1 of the factor (12 floats). On the
 *                   drone it rides in the Poll (Poll-PW, uwb_twr_frames.h:
 *                   the tail behind the Poll, flags in the Poll's n_agents byte)
 *   REQ_B  (type 0xC6, 112 B, on air 124): the timestamps (8 B), rows 2..5 of
 *                   the factor (24 floats), the requester's CI weight omega.
 *                   No gen and flags: they are REQ_A's (the decoder leaves
 *                   them 0, uwb_pw_request_from_wire takes REQ_A's), which
 *                   the reply binding of uwb_auth.h ties to this frame
 *   REPORT (type 0xC7,  82 B, on air 94): gen, flags, range, x, y, pxx, pxy, pyy, rows
 *                   0..1 of the responder's factor toward the requester (12
 *                   floats), the CI weight the responder applied (omega,
 *                   0 < omega <= 1 in both)
 * IEEE-754 binary32, little-endian. The factor is row-major: row r = the
 * sender's state r ([px, py, vx, vy, bx, by]). Version 2 (type 0xC3 with a
 * kind byte, CRC-16) and 0xC2 (before omega) are refused as OLD_VERSION. */
#define UWB_PW_TYPE_REQ_A 0xC5u
#define UWB_PW_TYPE_REQ_B 0xC6u
#define UWB_PW_TYPE_REPORT 0xC7u
#define UWB_PW_WIRE_N 6u /* state dimension carried */
#define UWB_PW_REQ_A_TAIL_BYTES 101u /* gen, 25 floats */
#define UWB_PW_REQ_A_BYTES (UWB_FRAME_HDR_BYTES + 1u + UWB_PW_REQ_A_TAIL_BYTES) /* 106 */
#define UWB_PW_REQ_B_BYTES 112u
#define UWB_PW_REPORT_BYTES 82u
#define UWB_PW_REQ_A_FRAME_BYTES (UWB_PW_REQ_A_BYTES + 12u)
#define UWB_PW_REQ_B_FRAME_BYTES (UWB_PW_REQ_B_BYTES + 12u) /* 124, as before */
#define UWB_PW_REPORT_FRAME_BYTES (UWB_PW_REPORT_BYTES + 12u)

enum { UWB_PW_KIND_REQ_A = 1, UWB_PW_KIND_REQ_B = 2, UWB_PW_KIND_REPORT = 3 };

/* Request flags (REQ_A/REQ_B) */
#define UWB_PW_FLAG_UNRESOLVED 0x01u /* requester lost the Report of its last exchange with dest; gen is its not-committed count */
/* Report flags */
#define UWB_PW_FLAG_COMMITTED 0x02u /* responder applied the range (else: refused, nothing changed on its side) */
#define UWB_PW_REQ_FLAGS_KNOWN UWB_PW_FLAG_UNRESOLVED
#define UWB_PW_REPORT_FLAGS_KNOWN UWB_PW_FLAG_COMMITTED

typedef struct {
  uint8_t kind, sender_id, dest_id, seq, gen, flags;
} uwb_pw_hdr_t;

typedef struct {
  uwb_pw_hdr_t h;
  float x_m, y_m;
  float pcol[11];        /* pxx, pxy, pyy, P[2][x], P[2][y], ..., P[5][x], P[5][y] */
  float sigma_r01[12];   /* factor rows 0..1, row-major */
} uwb_pw_req_a_msg_t;

typedef struct {
  uwb_pw_hdr_t h;
  uint64_t t_tx_poll_ticks, t_rx_answer_ticks, t_tx_final_ticks; /* 40 bits on the wire */
  float sigma_r25[24];   /* factor rows 2..5, row-major */
  float omega;           /* the requester's CI weight (uwb_pairwise.h), 0 < omega <= 1 */
} uwb_pw_req_b_msg_t;

typedef struct {
  uwb_pw_hdr_t h;
  float range_m;         /* >= 0; the range the responder measured */
  float x_m, y_m, pxx_m2, pxy_m2, pyy_m2; /* responder's estimate before its update */
  float sigma_r01[12];   /* rows 0..1 of the responder's factor toward the requester, before its update */
  float omega;           /* the CI weight the responder applied to this range, 0 < omega <= 1 */
} uwb_pw_report_msg_t;

/* Errors beyond the v1 codes */
enum { UWB_PEER_MSG_ERR_KIND = -8 /* decode: a v2 frame of another kind */ };

/* Encode/decode one pairwise frame body. Same contract as the Final: encode
 * returns the byte count or an error and leaves buf alone on error; decode
 * takes exactly one body, returns 0 or an error and writes *out only on
 * success. Checks: length (SHORT / OVERSIZED), type (VERSION, OLD_VERSION,
 * KIND for another pairwise type), sender != dest (IMPLAUSIBLE), finite
 * floats, flag bits, non-negative variances and range, omega (FIELD). The
 * kind field of the struct is set by encode's caller or not at all: encode
 * writes the right type. */
int uwb_pw_req_a_encode(const uwb_pw_req_a_msg_t *m, uint8_t *buf, size_t cap);
int uwb_pw_req_a_decode(const uint8_t *buf, size_t len, uwb_pw_req_a_msg_t *out);
int uwb_pw_req_b_encode(const uwb_pw_req_b_msg_t *m, uint8_t *buf, size_t cap);
int uwb_pw_req_b_decode(const uint8_t *buf, size_t len, uwb_pw_req_b_msg_t *out);
int uwb_pw_report_encode(const uwb_pw_report_msg_t *m, uint8_t *buf, size_t cap);
int uwb_pw_report_decode(const uint8_t *buf, size_t len, uwb_pw_report_msg_t *out);
/* REQ_A's gen and floats alone (UWB_PW_REQ_A_TAIL_BYTES), for the Poll-PW
 * frame; the header fields and flags of *out are left to the caller (encode
 * checks the flags all the same). */
int uwb_pw_req_a_encode_tail(const uwb_pw_req_a_msg_t *m, uint8_t *buf, size_t cap);
int uwb_pw_req_a_decode_tail(const uint8_t *buf, size_t len, uwb_pw_req_a_msg_t *out);

/* ---- Plausibility (issue 24): what an authenticated peer may claim ----
 * A key holder can still be wrong or lie; these refuse what no honest drone
 * in the configured area can send: a position outside the area, a
 * covariance that is not positive definite or has a variance outside
 * [var_min_m2, var_max_m2], a range beyond range_max_m. Every float field is
 * finite already (decode). */
typedef struct {
  float x_min_m, x_max_m, y_min_m, y_max_m; /* the configured flight area (with margin) */
  float var_min_m2, var_max_m2;             /* bounds of Pxx, Pyy */
  float range_max_m;                        /* longest plausible peer range */
} uwb_plausible_t;

/* Defaults: area [-100, 100] m in x and y, variances in [1e-6, 1e6] m^2
 * (upstream's Kalman floors its variances at 1e-6 and starts at 1e4),
 * range_max = the area's diagonal + 10 m. */
void uwb_plausible_default(uwb_plausible_t *p);
/* range_max from the area (diagonal + 10 m) after the area changed. */
void uwb_plausible_set_area(uwb_plausible_t *p, float x_min_m, float x_max_m, float y_min_m, float y_max_m);
/* 0 or UWB_PEER_MSG_ERR_IMPLAUSIBLE. */
int uwb_plausible_state(const uwb_plausible_t *p, float x_m, float y_m, float pxx_m2, float pxy_m2, float pyy_m2);
int uwb_plausible_range(const uwb_plausible_t *p, float range_m);
int uwb_peer_msg_plausible(const uwb_plausible_t *p, const uwb_peer_msg_t *m); /* only the valid parts (flags) */
int uwb_pw_req_a_plausible(const uwb_plausible_t *p, const uwb_pw_req_a_msg_t *m);
int uwb_pw_report_plausible(const uwb_plausible_t *p, const uwb_pw_report_msg_t *m);

/* Text for a UWB_PEER_MSG_ERR_* code (or "ok"). */
const char *uwb_peer_msg_strerror(int err);

/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no xorout);
 * "123456789" -> 0x29B1. No frame carries it since wire version 3 (the tag
 * of uwb_auth.h checks the frame end to end); kept for other users. */
uint16_t uwb_crc16_ccitt(const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* UWB_PEER_MSG_H */
