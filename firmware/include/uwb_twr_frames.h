/* Poll and Answer frames of the peer DS-TWR exchange; the third frame, Final,
 * is uwb_peer_msg_t (uwb_peer_msg.h). Wire version 3 (issue 24): every frame
 * starts with the common 4-byte header of uwb_peer_msg.h (type, sender,
 * dest, seq) and ends with the authentication trailer of uwb_auth.h
 * (4-byte counter, 8-byte SipHash-2-4 tag), which replaced the CRC-16. The
 * encoders here write the body (header included, trailer excluded: the
 * *_BYTES sizes) and return its length; uwb_auth_seal appends the trailer
 * (*_FRAME_BYTES on air). The decoders take a body uwb_auth_open accepted.
 * Frames are sent raw (no IEEE 802.15.4 MAC header) on deck B's dedicated UWB
 * channel; the DW1000 adds and checks its own FCS on top.
 *
 * Poll (type 0xB1, UWB_POLL_BYTES = 12, on air 24):
 *   0 type | 1 sender | 2 dest | 3 seq | 4..5 round (u16) | 6..8 slot_us
 *   (u24, sender's slot length, < 16.7 s) | 9 n_agents (bits 0..4; bit 7:
 *   Poll-PW's REQ_A flag UNRESOLVED, bits 5..6 zero) | 10..11 late_us (u16,
 *   how long after its slot start the sender sent it)
 * Answer (0xB2, 4 B, on air 16): 0 type | 1 sender | 2 dest | 3 seq
 * Pairwise (uwbB.scheme 4, uwb_pairwise.h): the Poll carries the requester's
 * REQ_A in the same frame, Poll-PW (0xB5, UWB_POLL_PW_BYTES = 113, on air
 * 125 + 2 FCS = 127, the DW1000's standard frame exactly): the 12 Poll bytes
 * (type 0xB5, REQ_A's one flag in bit 7 of n_agents), then REQ_A's tail, its
 * gen and 25 floats (uwb_peer_msg.h; its sender, dest and seq are the
 * Poll's). The responder answers with
 * Answer-PW (0xB3, UWB_ANSWER_PW_BYTES = 6, on air 18):
 *   0 type | 1 sender | 2 dest | 3 seq | 4 gen (the responder's commit count
 *   toward the requester) | 5 flags (UWB_PW_FLAG_UNRESOLVED or 0)
 * so the requester can settle an unresolved pair before it sends its Final
 * (uwb_pw_observe); the Final is the REQ_B frame, the fourth frame the
 * responder's Report (UWB_PW_REPORT_BYTES).
 * Version 2 of these frames (types 0xA1..0xA3, CRC-16, no tag) is refused
 * with UWB_PEER_MSG_ERR_OLD_VERSION (counted apart on the drone). */
#ifndef UWB_TWR_FRAMES_H
#define UWB_TWR_FRAMES_H

#include <stddef.h>
#include <stdint.h>

#include "uwb_auth.h"
#include "uwb_peer_msg.h"

#ifdef __cplusplus
extern "C" {
#endif

#define UWB_FRAME_POLL 0xB1u
#define UWB_FRAME_ANSWER 0xB2u
#define UWB_FRAME_ANSWER_PW 0xB3u
#define UWB_FRAME_POLL_PW 0xB5u
/* The Final frame's first byte is UWB_PEER_MSG_VERSION (0xC4), REQ_B's and
 * the Report's UWB_PW_TYPE_REQ_B / UWB_PW_TYPE_REPORT. */

#define UWB_POLL_BYTES 12u
#define UWB_ANSWER_BYTES 4u
#define UWB_ANSWER_PW_BYTES 6u
#define UWB_POLL_PW_BYTES (UWB_POLL_BYTES + UWB_PW_REQ_A_TAIL_BYTES) /* 113 */
#define UWB_POLL_FRAME_BYTES (UWB_POLL_BYTES + UWB_AUTH_TRAILER_BYTES)
#define UWB_ANSWER_FRAME_BYTES (UWB_ANSWER_BYTES + UWB_AUTH_TRAILER_BYTES)
#define UWB_ANSWER_PW_FRAME_BYTES (UWB_ANSWER_PW_BYTES + UWB_AUTH_TRAILER_BYTES)
#define UWB_POLL_PW_FRAME_BYTES (UWB_POLL_PW_BYTES + UWB_AUTH_TRAILER_BYTES) /* 125 */
#define UWB_SLOT_US_MAX 0xFFFFFFu /* the Poll's 24-bit slot length */
/* n_agents <= 63 in the Poll's byte 9 (6 bits since UWB_MAX_AGENTS = 32; up
 * to 31 the byte reads as it did with 5 bits and bit 5 unused, so a Poll of a
 * swarm of up to 31 is the same on the wire as before). */
#define UWB_POLL_N_AGENTS_MASK 0x3Fu
#define UWB_POLL_FLAG_UNRESOLVED 0x80u /* Poll-PW: REQ_A's UWB_PW_FLAG_UNRESOLVED */
#define UWB_POLL_FLAG_UNUSED 0x40u

typedef struct {
  uint8_t sender_id, dest_id, seq;
  uint16_t round;
  uint32_t slot_us;
  uint8_t n_agents;
  uint16_t late_us; /* sender's delay from its slot start to dwStartTransmit (tick jitter) */
} uwb_poll_frame_t;

typedef struct {
  uint8_t sender_id, dest_id, seq;
} uwb_answer_frame_t;

typedef struct {
  uint8_t sender_id, dest_id, seq, gen, flags;
} uwb_answer_pw_frame_t;

/* Errors (< 0) reuse the meaning of UWB_PEER_MSG_ERR_* codes; decode checks
 * length, type (OLD_VERSION for a version-2 type), sender != dest
 * (IMPLAUSIBLE) and the fields (FIELD). */
int uwb_poll_encode(const uwb_poll_frame_t *f, uint8_t *buf, size_t cap);
int uwb_poll_decode(const uint8_t *buf, size_t len, uwb_poll_frame_t *out);
int uwb_answer_encode(const uwb_answer_frame_t *f, uint8_t *buf, size_t cap);
int uwb_answer_decode(const uint8_t *buf, size_t len, uwb_answer_frame_t *out);
int uwb_answer_pw_encode(const uwb_answer_pw_frame_t *f, uint8_t *buf, size_t cap);
int uwb_answer_pw_decode(const uint8_t *buf, size_t len, uwb_answer_pw_frame_t *out);
/* Poll-PW: the Poll and the requester's REQ_A in one frame. REQ_A's sender,
 * dest and seq must be the Poll's (encode: FIELD otherwise; decode fills
 * them from the Poll; a NULL: the Poll part only, REQ_A's tail not decoded). */
int uwb_poll_pw_encode(const uwb_poll_frame_t *f, const uwb_pw_req_a_msg_t *a, uint8_t *buf, size_t cap);
int uwb_poll_pw_decode(const uint8_t *buf, size_t len, uwb_poll_frame_t *out, uwb_pw_req_a_msg_t *a);

#ifdef __cplusplus
}
#endif

#endif /* UWB_TWR_FRAMES_H */
