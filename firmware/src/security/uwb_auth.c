/* SipHash-2-4 and the frame trailer of uwb_auth.h. SipHash as specified in
 * Aumasson, Bernstein, "SipHash: a fast short-input PRF" (2012), section 2:
 * four 64-bit words initialised from the key and the constants
 * "somepseudorandomlygeneratedbytes", c = 2 SipRounds per 8-byte message word
 * (little-endian), the last word carrying the length mod 256 in its top byte,
 * then v2 ^= 0xff and d = 4 SipRounds; the output is v0 ^ v1 ^ v2 ^ v3. */
#include "uwb_auth.h"

#include <string.h>

static uint64_t rotl(uint64_t x, unsigned b) { return (x << b) | (x >> (64u - b)); }

static uint64_t load_le64(const uint8_t *p) {
  uint64_t v = 0;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  /* the Cortex-M4 and the host are little-endian: one copy (two word loads
   * on the M4, unaligned allowed) instead of eight byte loads and shifts */
  memcpy(&v, p, sizeof v);
#else
  for (unsigned i = 0; i < 8u; i++) v |= (uint64_t)p[i] << (8u * i);
#endif
  return v;
}

static void store_le(uint8_t *p, uint64_t v, unsigned bytes) {
  for (unsigned i = 0; i < bytes; i++) p[i] = (uint8_t)(v >> (8u * i));
}

static void sip_round(uwb_siphash_t *s) {
  s->v0 += s->v1;
  s->v1 = rotl(s->v1, 13) ^ s->v0;
  s->v0 = rotl(s->v0, 32);
  s->v2 += s->v3;
  s->v3 = rotl(s->v3, 16) ^ s->v2;
  s->v0 += s->v3;
  s->v3 = rotl(s->v3, 21) ^ s->v0;
  s->v2 += s->v1;
  s->v1 = rotl(s->v1, 17) ^ s->v2;
  s->v2 = rotl(s->v2, 32);
}

static void compress(uwb_siphash_t *s, uint64_t m) {
  s->v3 ^= m;
  sip_round(s);
  sip_round(s);
  s->v0 ^= m;
}

void uwb_auth_key_from_bytes(uwb_auth_key_t *key, const uint8_t bytes[UWB_AUTH_KEY_BYTES]) {
  if (key == NULL || bytes == NULL) return;
  key->k0 = load_le64(bytes);
  key->k1 = load_le64(bytes + 8);
}

void uwb_siphash_init(uwb_siphash_t *s, const uwb_auth_key_t *key) {
  s->v0 = key->k0 ^ 0x736f6d6570736575ull; /* "somepseu" */
  s->v1 = key->k1 ^ 0x646f72616e646f6dull; /* "dorandom" */
  s->v2 = key->k0 ^ 0x6c7967656e657261ull; /* "lygenera" */
  s->v3 = key->k1 ^ 0x7465646279746573ull; /* "tedbytes" */
  s->tail = 0;
  s->len = 0;
}

void uwb_siphash_update(uwb_siphash_t *st, const uint8_t *data, size_t len) {
  /* On a copy: stores through a byte pointer may alias *st, so the rounds on
   * *st itself would go through memory at every step. */
  uwb_siphash_t h = *st;
  uwb_siphash_t *const s = &h;
  size_t i = 0;
  /* finish a partial word first */
  while (i < len && (s->len & 7u) != 0u) {
    s->tail |= (uint64_t)data[i++] << (8u * (s->len & 7u));
    if ((++s->len & 7u) == 0u) {
      compress(s, s->tail);
      s->tail = 0;
    }
  }
  for (; i + 8u <= len; i += 8u) {
    compress(s, load_le64(data + i));
    s->len += 8u;
  }
  for (; i < len; i++) {
    s->tail |= (uint64_t)data[i] << (8u * (s->len & 7u));
    s->len++;
  }
  *st = h;
}

uint64_t uwb_siphash_final(const uwb_siphash_t *s) {
  uwb_siphash_t f = *s;
  compress(&f, f.tail | ((uint64_t)(f.len & 0xFFu) << 56));
  f.v2 ^= 0xFFu;
  for (int r = 0; r < 4; r++) sip_round(&f);
  return f.v0 ^ f.v1 ^ f.v2 ^ f.v3;
}

uint64_t uwb_siphash24(const uwb_auth_key_t *key, const uint8_t *data, size_t len) {
  uwb_siphash_t s;
  uwb_siphash_init(&s, key);
  uwb_siphash_update(&s, data, len);
  return uwb_siphash_final(&s);
}

/* tag = SipHash(key, ctr || reply_to || body) */
static uint64_t frame_tag(const uwb_auth_key_t *key, const uint8_t *body, size_t body_len, uint32_t ctr,
                          uint32_t reply_to) {
  uint8_t pre[8];
  store_le(pre, ctr, 4u);
  store_le(pre + 4, reply_to, 4u);
  uwb_siphash_t s;
  uwb_siphash_init(&s, key);
  uwb_siphash_update(&s, pre, sizeof pre);
  uwb_siphash_update(&s, body, body_len);
  return uwb_siphash_final(&s);
}

int uwb_auth_seal(const uwb_auth_key_t *key, uint8_t *buf, size_t body_len, size_t cap, uint32_t ctr,
                  uint32_t reply_to) {
  if (key == NULL || buf == NULL) return UWB_AUTH_ERR_ARG;
  if (body_len == 0u || cap < body_len || cap - body_len < UWB_AUTH_TRAILER_BYTES) return UWB_AUTH_ERR_SHORT;
  if (ctr == 0u) return UWB_AUTH_ERR_COUNTER;
  const uint64_t tag = frame_tag(key, buf, body_len, ctr, reply_to);
  store_le(buf + body_len, ctr, UWB_AUTH_CTR_BYTES);
  store_le(buf + body_len + UWB_AUTH_CTR_BYTES, tag, UWB_AUTH_TAG_BYTES);
  return (int)(body_len + UWB_AUTH_TRAILER_BYTES);
}

uint32_t uwb_auth_peek_ctr(const uint8_t *buf, size_t len) {
  if (buf == NULL || len <= UWB_AUTH_TRAILER_BYTES) return 0u;
  const uint8_t *p = buf + len - UWB_AUTH_TRAILER_BYTES;
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

int uwb_auth_open(const uwb_auth_key_t *key, const uint8_t *buf, size_t len, uint32_t reply_to, uint32_t *ctr) {
  if (key == NULL || buf == NULL || ctr == NULL) return UWB_AUTH_ERR_ARG;
  if (len <= UWB_AUTH_TRAILER_BYTES) return UWB_AUTH_ERR_SHORT;
  const size_t body = len - UWB_AUTH_TRAILER_BYTES;
  const uint32_t c = uwb_auth_peek_ctr(buf, len);
  const uint64_t want = frame_tag(key, buf, body, c, reply_to);
  const uint64_t got = load_le64(buf + body + UWB_AUTH_CTR_BYTES);
  /* no early exit: the comparison takes the same time for every wrong tag */
  if ((want ^ got) != 0u) return UWB_AUTH_ERR_FORGED;
  *ctr = c;
  return (int)body;
}

uint32_t uwb_auth_key_id(const uwb_auth_key_t *key) {
  if (key == NULL || (key->k0 == 0u && key->k1 == 0u)) return 0u;
  static const uint8_t kText[] = {'u', 'w', 'b', 'B', ' ', 'k', 'e', 'y', ' ', 'i', 'd'};
  const uint32_t id = (uint32_t)uwb_siphash24(key, kText, sizeof kText);
  return id != 0u ? id : 1u;
}

uint32_t uwb_auth_tx_next(uwb_auth_tx_t *tx) {
  if (tx == NULL || tx->next == 0u || tx->next >= tx->limit) return 0u;
  return tx->next++;
}

int uwb_replay_check(const uwb_replay_t *w, uint32_t ctr) {
  if (w == NULL || ctr == 0u) return UWB_AUTH_ERR_REPLAYED;
  if (w->last == 0u || ctr > w->last) return 0;
  const uint32_t d = w->last - ctr;
  if (d >= UWB_AUTH_WINDOW) return UWB_AUTH_ERR_REPLAYED;
  return (w->seen >> d) & 1u ? UWB_AUTH_ERR_REPLAYED : 0;
}

void uwb_replay_accept(uwb_replay_t *w, uint32_t ctr) {
  if (w == NULL || ctr == 0u) return;
  if (w->last == 0u || ctr > w->last) {
    const uint32_t shift = w->last == 0u ? UWB_AUTH_WINDOW : ctr - w->last;
    w->seen = shift >= UWB_AUTH_WINDOW ? 1u : (w->seen << shift) | 1u;
    w->last = ctr;
  } else if (w->last - ctr < UWB_AUTH_WINDOW) {
    w->seen |= 1u << (w->last - ctr);
  }
}

const char *uwb_auth_strerror(int err) {
  switch (err) {
    case UWB_AUTH_ERR_ARG: return "null argument";
    case UWB_AUTH_ERR_SHORT: return "frame too short for the authentication trailer";
    case UWB_AUTH_ERR_FORGED: return "authentication tag mismatch (forged or altered frame, wrong key)";
    case UWB_AUTH_ERR_REPLAYED: return "frame counter already seen or too old (replay)";
    case UWB_AUTH_ERR_COUNTER: return "frame counter 0 or the counter reservation is used up";
    default: return err >= 0 ? "ok" : "unknown error";
  }
}
