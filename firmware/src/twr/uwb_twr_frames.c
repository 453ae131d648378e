/* Codec of the Poll and Answer frames (wire version 3); layouts in
 * uwb_twr_frames.h. Bodies only: the authentication trailer is uwb_auth.h's. */
#include "uwb_twr_frames.h"

static void put_hdr(uint8_t *buf, uint8_t type, uint8_t sender, uint8_t dest, uint8_t seq) {
  buf[0] = type;
  buf[1] = sender;
  buf[2] = dest;
  buf[3] = seq;
}

/* Type, length, ids (sender = dest is implausible), shared by the decoders. */
static int check_frame(const uint8_t *buf, size_t len, size_t want, uint8_t type) {
  if (buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (len < 1u) return UWB_PEER_MSG_ERR_SHORT;
  if (buf[0] != type) return uwb_frame_type_is_old(buf[0]) ? UWB_PEER_MSG_ERR_OLD_VERSION : UWB_PEER_MSG_ERR_VERSION;
  if (len < want) return UWB_PEER_MSG_ERR_SHORT;
  if (len > want) return UWB_PEER_MSG_ERR_OVERSIZED;
  if (buf[1] == buf[2]) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  return 0;
}

static int poll_fields_ok(const uwb_poll_frame_t *f) {
  return f->slot_us <= UWB_SLOT_US_MAX && f->n_agents <= UWB_POLL_N_AGENTS_MASK;
}

/* flags_bit: Poll-PW's REQ_A UNRESOLVED flag, in bit 7 of the n_agents byte. */
static void put_poll(const uwb_poll_frame_t *f, uint8_t type, uint8_t flags_bit, uint8_t *buf) {
  put_hdr(buf, type, f->sender_id, f->dest_id, f->seq);
  buf[4] = (uint8_t)(f->round & 0xFFu);
  buf[5] = (uint8_t)(f->round >> 8);
  for (unsigned i = 0; i < 3u; i++) buf[6u + i] = (uint8_t)(f->slot_us >> (8u * i));
  buf[9] = (uint8_t)(f->n_agents | flags_bit);
  buf[10] = (uint8_t)(f->late_us & 0xFFu);
  buf[11] = (uint8_t)(f->late_us >> 8);
}

static int get_poll(const uint8_t *buf, uwb_poll_frame_t *f) {
  f->sender_id = buf[1];
  f->dest_id = buf[2];
  f->seq = buf[3];
  f->round = (uint16_t)(buf[4] | ((uint16_t)buf[5] << 8));
  f->slot_us = 0;
  for (unsigned i = 0; i < 3u; i++) f->slot_us |= (uint32_t)buf[6u + i] << (8u * i);
  f->n_agents = (uint8_t)(buf[9] & UWB_POLL_N_AGENTS_MASK);
  f->late_us = (uint16_t)(buf[10] | ((uint16_t)buf[11] << 8));
  return f->slot_us == 0u || f->n_agents < 2u ? UWB_PEER_MSG_ERR_FIELD : 0;
}

int uwb_poll_encode(const uwb_poll_frame_t *f, uint8_t *buf, size_t cap) {
  if (f == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_POLL_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  if (!poll_fields_ok(f)) return UWB_PEER_MSG_ERR_FIELD;
  put_poll(f, (uint8_t)UWB_FRAME_POLL, 0u, buf);
  return (int)UWB_POLL_BYTES;
}

int uwb_poll_decode(const uint8_t *buf, size_t len, uwb_poll_frame_t *out) {
  if (out == NULL) return UWB_PEER_MSG_ERR_ARG;
  int rc = check_frame(buf, len, UWB_POLL_BYTES, (uint8_t)UWB_FRAME_POLL);
  if (rc != 0) return rc;
  if (buf[9] & ~UWB_POLL_N_AGENTS_MASK) return UWB_PEER_MSG_ERR_FIELD; /* no flags in a plain Poll */
  uwb_poll_frame_t f;
  rc = get_poll(buf, &f);
  if (rc != 0) return rc;
  *out = f;
  return 0;
}

int uwb_poll_pw_encode(const uwb_poll_frame_t *f, const uwb_pw_req_a_msg_t *a, uint8_t *buf, size_t cap) {
  if (f == NULL || a == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_POLL_PW_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  if (!poll_fields_ok(f) || a->h.sender_id != f->sender_id || a->h.dest_id != f->dest_id || a->h.seq != f->seq)
    return UWB_PEER_MSG_ERR_FIELD;
  const int rc = uwb_pw_req_a_encode_tail(a, buf + UWB_POLL_BYTES, cap - UWB_POLL_BYTES);
  if (rc < 0) return rc;
  put_poll(f, (uint8_t)UWB_FRAME_POLL_PW, (a->h.flags & UWB_PW_FLAG_UNRESOLVED) ? UWB_POLL_FLAG_UNRESOLVED : 0u,
           buf);
  return (int)UWB_POLL_PW_BYTES;
}

int uwb_poll_pw_decode(const uint8_t *buf, size_t len, uwb_poll_frame_t *out, uwb_pw_req_a_msg_t *a) {
  if (out == NULL) return UWB_PEER_MSG_ERR_ARG;
  int rc = check_frame(buf, len, UWB_POLL_PW_BYTES, (uint8_t)UWB_FRAME_POLL_PW);
  if (rc != 0) return rc;
  uwb_poll_frame_t f;
  rc = get_poll(buf, &f);
  if (rc != 0) return rc;
  if (buf[9] & UWB_POLL_FLAG_UNUSED) return UWB_PEER_MSG_ERR_FIELD;
  if (a == NULL) { /* the Poll part only */
    *out = f;
    return 0;
  }
  uwb_pw_req_a_msg_t m;
  m.h.kind = UWB_PW_KIND_REQ_A;
  m.h.sender_id = f.sender_id;
  m.h.dest_id = f.dest_id;
  m.h.seq = f.seq;
  m.h.flags = (buf[9] & UWB_POLL_FLAG_UNRESOLVED) ? UWB_PW_FLAG_UNRESOLVED : 0u;
  rc = uwb_pw_req_a_decode_tail(buf + UWB_POLL_BYTES, UWB_PW_REQ_A_TAIL_BYTES, &m);
  if (rc != 0) return rc;
  *out = f;
  *a = m;
  return 0;
}

int uwb_answer_encode(const uwb_answer_frame_t *f, uint8_t *buf, size_t cap) {
  if (f == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_ANSWER_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  put_hdr(buf, (uint8_t)UWB_FRAME_ANSWER, f->sender_id, f->dest_id, f->seq);
  return (int)UWB_ANSWER_BYTES;
}

int uwb_answer_decode(const uint8_t *buf, size_t len, uwb_answer_frame_t *out) {
  if (out == NULL) return UWB_PEER_MSG_ERR_ARG;
  const int rc = check_frame(buf, len, UWB_ANSWER_BYTES, (uint8_t)UWB_FRAME_ANSWER);
  if (rc != 0) return rc;
  out->sender_id = buf[1];
  out->dest_id = buf[2];
  out->seq = buf[3];
  return 0;
}

int uwb_answer_pw_encode(const uwb_answer_pw_frame_t *f, uint8_t *buf, size_t cap) {
  if (f == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_ANSWER_PW_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  if (f->flags & ~UWB_PW_REQ_FLAGS_KNOWN) return UWB_PEER_MSG_ERR_FIELD;
  put_hdr(buf, (uint8_t)UWB_FRAME_ANSWER_PW, f->sender_id, f->dest_id, f->seq);
  buf[4] = f->gen;
  buf[5] = f->flags;
  return (int)UWB_ANSWER_PW_BYTES;
}

int uwb_answer_pw_decode(const uint8_t *buf, size_t len, uwb_answer_pw_frame_t *out) {
  if (out == NULL) return UWB_PEER_MSG_ERR_ARG;
  const int rc = check_frame(buf, len, UWB_ANSWER_PW_BYTES, (uint8_t)UWB_FRAME_ANSWER_PW);
  if (rc != 0) return rc;
  if (buf[5] & ~UWB_PW_REQ_FLAGS_KNOWN) return UWB_PEER_MSG_ERR_FIELD;
  out->sender_id = buf[1];
  out->dest_id = buf[2];
  out->seq = buf[3];
  out->gen = buf[4];
  out->flags = buf[5];
  return 0;
}
