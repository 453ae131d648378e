/* Byte codec of uwb_peer_msg_t; the layout table is in uwb_peer_msg.h. */
#include "uwb_peer_msg.h"

#include <math.h>
#include <string.h>

#define OFF_VERSION 0u
#define OFF_SENDER 1u
#define OFF_DEST 2u
#define OFF_SEQ 3u
#define OFF_T_TX_POLL 4u
#define OFF_T_RX_ANSWER 9u
#define OFF_T_TX_FINAL 14u
#define OFF_X 19u
#define OFF_Y 23u
#define OFF_PXX 27u
#define OFF_PXY 31u
#define OFF_PYY 35u
#define OFF_FLAGS 39u
#define OFF_CRC 40u

_Static_assert(OFF_CRC + 2u == UWB_PEER_MSG_BYTES, "layout must fill the message exactly");
_Static_assert(sizeof(float) == 4, "wire format carries IEEE-754 binary32");

uint16_t uwb_crc16_ccitt(const uint8_t *data, size_t len) {
  uint16_t crc = 0xFFFFu;
  for (size_t i = 0; i < len; i++) {
    crc ^= (uint16_t)((uint16_t)data[i] << 8);
    for (int b = 0; b < 8; b++) {
      crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
    }
  }
  return crc;
}

static void put_u40(uint8_t *p, uint64_t v) {
  for (unsigned i = 0; i < 5u; i++) p[i] = (uint8_t)(v >> (8u * i));
}

static uint64_t get_u40(const uint8_t *p) {
  uint64_t v = 0;
  for (unsigned i = 0; i < 5u; i++) v |= (uint64_t)p[i] << (8u * i);
  return v;
}

/* memcpy keeps the bit pattern without aliasing UB; the shifts fix the byte order. */
static void put_f32(uint8_t *p, float f) {
  uint32_t u;
  memcpy(&u, &f, sizeof u);
  for (unsigned i = 0; i < 4u; i++) p[i] = (uint8_t)(u >> (8u * i));
}

static float get_f32(const uint8_t *p) {
  uint32_t u = 0;
  for (unsigned i = 0; i < 4u; i++) u |= (uint32_t)p[i] << (8u * i);
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}

/* Shared by encode and decode so nothing is sent that would be refused. */
static int check_fields(const uwb_peer_msg_t *m) {
  if (!isfinite(m->x_m) || !isfinite(m->y_m) || !isfinite(m->pxx_m2) || !isfinite(m->pxy_m2) ||
      !isfinite(m->pyy_m2)) {
    return UWB_PEER_MSG_ERR_NONFINITE;
  }
  if ((m->flags & (uint8_t)~UWB_PEER_MSG_FLAGS_KNOWN) != 0u) return UWB_PEER_MSG_ERR_FIELD;
  if ((m->flags & UWB_PEER_MSG_FLAG_COV_VALID) && (m->pxx_m2 < 0.0f || m->pyy_m2 < 0.0f)) {
    return UWB_PEER_MSG_ERR_FIELD;
  }
  return 0;
}

int uwb_peer_msg_encode(const uwb_peer_msg_t *m, uint8_t *buf, size_t cap) {
  if (m == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_PEER_MSG_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  const int rc = check_fields(m);
  if (rc != 0) return rc;

  buf[OFF_VERSION] = (uint8_t)UWB_PEER_MSG_VERSION;
  buf[OFF_SENDER] = m->sender_id;
  buf[OFF_DEST] = m->dest_id;
  buf[OFF_SEQ] = m->seq;
  put_u40(&buf[OFF_T_TX_POLL], m->t_tx_poll_ticks & UWB_TICKS_MASK_40);
  put_u40(&buf[OFF_T_RX_ANSWER], m->t_rx_answer_ticks & UWB_TICKS_MASK_40);
  put_u40(&buf[OFF_T_TX_FINAL], m->t_tx_final_ticks & UWB_TICKS_MASK_40);
  put_f32(&buf[OFF_X], m->x_m);
  put_f32(&buf[OFF_Y], m->y_m);
  put_f32(&buf[OFF_PXX], m->pxx_m2);
  put_f32(&buf[OFF_PXY], m->pxy_m2);
  put_f32(&buf[OFF_PYY], m->pyy_m2);
  buf[OFF_FLAGS] = m->flags;
  const uint16_t crc = uwb_crc16_ccitt(buf, OFF_CRC);
  buf[OFF_CRC] = (uint8_t)(crc & 0xFFu);
  buf[OFF_CRC + 1u] = (uint8_t)(crc >> 8);
  return (int)UWB_PEER_MSG_BYTES;
}

int uwb_peer_msg_decode(const uint8_t *buf, size_t len, uwb_peer_msg_t *out) {
  if (buf == NULL || out == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (len < UWB_PEER_MSG_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  if (len > UWB_PEER_MSG_BYTES) return UWB_PEER_MSG_ERR_OVERSIZED;
  if (buf[OFF_VERSION] != (uint8_t)UWB_PEER_MSG_VERSION) return UWB_PEER_MSG_ERR_VERSION;
  const uint16_t crc = (uint16_t)(buf[OFF_CRC] | ((uint16_t)buf[OFF_CRC + 1u] << 8));
  if (crc != uwb_crc16_ccitt(buf, OFF_CRC)) return UWB_PEER_MSG_ERR_CRC;

  uwb_peer_msg_t m;
  m.sender_id = buf[OFF_SENDER];
  m.dest_id = buf[OFF_DEST];
  m.seq = buf[OFF_SEQ];
  m.t_tx_poll_ticks = get_u40(&buf[OFF_T_TX_POLL]);
  m.t_rx_answer_ticks = get_u40(&buf[OFF_T_RX_ANSWER]);
  m.t_tx_final_ticks = get_u40(&buf[OFF_T_TX_FINAL]);
  m.x_m = get_f32(&buf[OFF_X]);
  m.y_m = get_f32(&buf[OFF_Y]);
  m.pxx_m2 = get_f32(&buf[OFF_PXX]);
  m.pxy_m2 = get_f32(&buf[OFF_PXY]);
  m.pyy_m2 = get_f32(&buf[OFF_PYY]);
  m.flags = buf[OFF_FLAGS];
  const int rc = check_fields(&m);
  if (rc != 0) return rc;
  *out = m;
  return 0;
}

const char *uwb_peer_msg_strerror(int err) {
  switch (err) {
    case 0: return "ok";
    case UWB_PEER_MSG_ERR_ARG: return "null argument";
    case UWB_PEER_MSG_ERR_SHORT: return "buffer too short";
    case UWB_PEER_MSG_ERR_OVERSIZED: return "buffer longer than a message";
    case UWB_PEER_MSG_ERR_VERSION: return "unknown version/type byte";
    case UWB_PEER_MSG_ERR_CRC: return "checksum mismatch";
    case UWB_PEER_MSG_ERR_NONFINITE: return "non-finite float field";
    case UWB_PEER_MSG_ERR_FIELD: return "invalid field (flags or negative variance)";
    default: return "unknown error";
  }
}
