/* Broadcast swarm ranging: frame codec, rotation, table, DS-TWR from
 * consecutive frames. Documented in uwb_swarm_ranging.h. */
#include "uwb_swarm_ranging.h"

#include <math.h>
#include <string.h>

#include "uwb_dstwr.h" /* the DW1000 tick constants only: this file links without src/twr */

_Static_assert(UWB_SR_MAX_NEIGHBOURS <= 32u, "uwb_sr_t.nb_fresh holds a bit per table slot");

static uint64_t ticks_diff(uint64_t later, uint64_t earlier) { return (later - earlier) & UWB_DW_TICKS_MASK; }

static void put_u16(uint8_t *p, uint16_t v) {
  p[0] = (uint8_t)(v & 0xFFu);
  p[1] = (uint8_t)(v >> 8);
}
static uint16_t get_u16(const uint8_t *p) { return (uint16_t)(p[0] | ((uint16_t)p[1] << 8)); }
static void put_u40(uint8_t *p, uint64_t v) {
  for (unsigned i = 0; i < 5u; ++i) p[i] = (uint8_t)((v >> (8u * i)) & 0xFFu);
}
static uint64_t get_u40(const uint8_t *p) {
  return (uint64_t)p[0] | ((uint64_t)p[1] << 8) | ((uint64_t)p[2] << 16) | ((uint64_t)p[3] << 24) |
         ((uint64_t)p[4] << 32);
}
static void put_f32(uint8_t *p, float f) {
  uint32_t u;
  memcpy(&u, &f, sizeof u);
  for (unsigned i = 0; i < 4u; ++i) p[i] = (uint8_t)((u >> (8u * i)) & 0xFFu);
}
static float get_f32(const uint8_t *p) {
  const uint32_t u = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}

int uwb_sr_encode(const uwb_sr_frame_t *f, uint8_t *buf, size_t cap) {
  if (f == NULL || buf == NULL) return UWB_SR_ERR_ARG;
  if (f->n_rx > UWB_SR_MAX_SLOTS || f->sender_id == UWB_SR_NO_ID) return UWB_SR_ERR_FIELD;
  const size_t len = UWB_SR_HEADER_BYTES + (size_t)f->n_rx * UWB_SR_ENTRY_BYTES;
  if (cap < len) return UWB_SR_ERR_LENGTH;
  buf[0] = (uint8_t)UWB_SR_FRAME_TYPE;
  put_u16(buf + 1, f->sender_id);
  buf[3] = f->seq;
  put_u40(buf + 4, f->tx_ts & UWB_DW_TICKS_MASK);
  put_u16(buf + 9, f->period_ms);
  put_f32(buf + 11, f->state.x_m);
  put_f32(buf + 15, f->state.y_m);
  put_f32(buf + 19, f->state.pxx_m2);
  put_f32(buf + 23, f->state.pxy_m2);
  put_f32(buf + 27, f->state.pyy_m2);
  buf[31] = f->n_rx;
  for (unsigned k = 0; k < f->n_rx; ++k) {
    uint8_t *e = buf + UWB_SR_HEADER_BYTES + k * UWB_SR_ENTRY_BYTES;
    put_u16(e, f->rx[k].id);
    e[2] = f->rx[k].seq;
    put_u40(e + 3, f->rx[k].rx_ts & UWB_DW_TICKS_MASK);
  }
  return (int)len;
}

/* A frame's header into *f (all but the entries; f->n_rx their count) and
 * the checks on its entries (each names a drone other than the sender, and
 * no other entry names it), which are not copied: len or an error. *mine:
 * the index of the entry naming `me`, -1 if none (UWB_SR_NO_ID: none, as no
 * entry passes naming it). On an error *f may hold part of the header. */
static int decode_checked(const uint8_t *buf, size_t len, uint16_t me, uwb_sr_frame_t *f, int *mine) {
  if (len < UWB_SR_HEADER_BYTES) return UWB_SR_ERR_LENGTH;
  if (buf[0] != UWB_SR_FRAME_TYPE) return UWB_SR_ERR_TYPE;
  const uint8_t n = buf[31];
  if (n > UWB_SR_MAX_SLOTS) return UWB_SR_ERR_FIELD;
  if (len != UWB_SR_HEADER_BYTES + (size_t)n * UWB_SR_ENTRY_BYTES) return UWB_SR_ERR_LENGTH;
  f->sender_id = get_u16(buf + 1);
  f->seq = buf[3];
  f->tx_ts = get_u40(buf + 4);
  f->period_ms = get_u16(buf + 9);
  f->state.x_m = get_f32(buf + 11);
  f->state.y_m = get_f32(buf + 15);
  f->state.pxx_m2 = get_f32(buf + 19);
  f->state.pxy_m2 = get_f32(buf + 23);
  f->state.pyy_m2 = get_f32(buf + 27);
  f->n_rx = n;
  if (f->sender_id == UWB_SR_NO_ID || f->period_ms < UWB_SR_MIN_PERIOD_MS || f->period_ms > UWB_SR_MAX_PERIOD_MS)
    return UWB_SR_ERR_FIELD;
  const float v[5] = {f->state.x_m, f->state.y_m, f->state.pxx_m2, f->state.pxy_m2, f->state.pyy_m2};
  for (unsigned i = 0; i < 5u; ++i)
    if (!isfinite(v[i])) return UWB_SR_ERR_FIELD;
  const uint8_t *const entries = buf + UWB_SR_HEADER_BYTES;
  int found = -1;
  uint32_t seen = 0; /* bit id % 32 of the ids so far: only an id whose bit is set can repeat one */
  for (unsigned k = 0; k < n; ++k) {
    const uint16_t id = get_u16(entries + k * UWB_SR_ENTRY_BYTES);
    if (id == UWB_SR_NO_ID || id == f->sender_id) return UWB_SR_ERR_FIELD;
    const uint32_t bit = (uint32_t)1 << (id & 31u);
    if (seen & bit)
      for (unsigned q = 0; q < k; ++q)
        if (get_u16(entries + q * UWB_SR_ENTRY_BYTES) == id) return UWB_SR_ERR_FIELD; /* one entry per neighbour */
    seen |= bit;
    if (id == me) found = (int)k;
  }
  *mine = found;
  return (int)len;
}

/* uwb_sr_decode into *out itself: on an error *out may hold part of the frame. */
static int decode_into(const uint8_t *buf, size_t len, uwb_sr_frame_t *out) {
  int mine;
  const int rc = decode_checked(buf, len, UWB_SR_NO_ID, out, &mine);
  if (rc < 0) return rc;
  for (unsigned k = 0; k < out->n_rx; ++k) {
    const uint8_t *e = buf + UWB_SR_HEADER_BYTES + k * UWB_SR_ENTRY_BYTES;
    out->rx[k].id = get_u16(e);
    out->rx[k].seq = e[2];
    out->rx[k].rx_ts = get_u40(e + 3);
  }
  return rc;
}

int uwb_sr_decode(const uint8_t *buf, size_t len, uwb_sr_frame_t *out) {
  if (buf == NULL || out == NULL) return UWB_SR_ERR_ARG;
  uwb_sr_frame_t f;
  const int rc = decode_into(buf, len, &f);
  if (rc >= 0) *out = f; /* *out untouched on an error */
  return rc;
}

int uwb_sr_init(uwb_sr_t *sr, uint16_t my_id, uint16_t period_ms, uint16_t age_ms, const uwb_auth_key_t *key) {
  if (sr == NULL || my_id == UWB_SR_NO_ID || period_ms < UWB_SR_MIN_PERIOD_MS || period_ms > UWB_SR_MAX_PERIOD_MS ||
      age_ms < period_ms)
    return UWB_SR_ERR_ARG;
  memset(sr, 0, sizeof *sr);
  sr->my_id = my_id;
  sr->period_ms = period_ms;
  sr->age_ms = age_ms;
  sr->key = key;
  sr->auth_tx.next = 1u;
  sr->auth_tx.limit = UINT32_MAX;
  uwb_plausible_default(&sr->plausible);
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i) sr->nb_id[i] = UWB_SR_NO_ID;
  sr->fuse_tokens = 1.0f;
  return 0;
}

uint16_t uwb_sr_period_ms(unsigned n_agents, uint32_t airtime_us, uint32_t guard_us) {
  const uint64_t aloha_us = 6u * (uint64_t)airtime_us;
  const uint64_t per_us = aloha_us > guard_us ? aloha_us : guard_us;
  const uint64_t ms = ((uint64_t)n_agents * per_us + 999u) / 1000u;
  if (ms < UWB_SR_AUTO_MIN_PERIOD_MS) return (uint16_t)UWB_SR_AUTO_MIN_PERIOD_MS;
  if (ms > UWB_SR_MAX_PERIOD_MS) return (uint16_t)UWB_SR_MAX_PERIOD_MS;
  return (uint16_t)ms;
}

int uwb_sr_fuse(uwb_sr_t *sr, uint16_t peer_id, uint32_t now_ms, float rate_hz) {
  if (sr == NULL) return 0;
  if (!(rate_hz > 0.0f)) return 1;
  uwb_sr_neighbour_t *p = NULL;
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i)
    if (sr->nb_id[i] == peer_id) p = &sr->nb[i];
  if (p == NULL) return 0; /* not in the table: no range of it can be current */
  sr->fuse_tokens += rate_hz * (float)(uint32_t)(now_ms - sr->fuse_ms) * 1e-3f;
  if (sr->fuse_tokens > (float)UWB_SR_FUSE_BURST) sr->fuse_tokens = (float)UWB_SR_FUSE_BURST;
  sr->fuse_ms = now_ms;
  if (sr->fuse_tokens < 1.0f) return 0;
  const unsigned n = uwb_sr_neighbours(sr);
  const float gap_ms = (float)n * 1e3f / rate_hz;
  if (p->fused_ever && (float)(uint32_t)(now_ms - p->last_fused_ms) < gap_ms) return 0;
  sr->fuse_tokens -= 1.0f;
  p->fused_ever = 1u;
  p->last_fused_ms = now_ms;
  return 1;
}

unsigned uwb_sr_neighbours(const uwb_sr_t *sr) {
  unsigned n = 0;
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i) n += sr->nb_id[i] != UWB_SR_NO_ID;
  return n;
}

/* Drops the neighbours silent for more than age_ms. The scan runs only when
 * one of them can be (uwb_sr_t.age_left_ms); otherwise the bound is moved on
 * to now, so that a clock going backwards (a wrapped difference) scans too. */
static void age_table(uwb_sr_t *sr, uint32_t now_ms) {
  const uint32_t since = now_ms - sr->aged_at_ms;
  sr->aged_at_ms = now_ms;
  if (since < sr->age_left_ms) {
    sr->age_left_ms -= since;
    return;
  }
  uint32_t left = (uint32_t)sr->age_ms + 1u; /* an empty table, or entries heard just now */
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i) {
    if (sr->nb_id[i] == UWB_SR_NO_ID) continue;
    const uint32_t silent = now_ms - sr->nb_heard_ms[i];
    if (silent > sr->age_ms) {
      sr->nb_id[i] = UWB_SR_NO_ID;
      ++sr->counts.aged_out;
    } else if (sr->age_ms - silent + 1u < left) {
      left = sr->age_ms - silent + 1u;
    }
  }
  sr->age_left_ms = left;
}

int uwb_sr_build(uwb_sr_t *sr, uint64_t tx_ts, uint32_t now_ms, const uwb_sr_state_t *me, uint8_t *buf, size_t cap) {
  if (sr == NULL || me == NULL || buf == NULL) return UWB_SR_ERR_ARG;
  age_table(sr, now_ms);
  uwb_sr_frame_t f;
  f.sender_id = sr->my_id;
  f.seq = sr->seq;
  f.tx_ts = tx_ts & UWB_DW_TICKS_MASK;
  f.period_ms = sr->period_ms;
  f.state = *me;
  f.n_rx = 0;
  /* The rotation: among neighbours heard since our last frame, the ones
   * carried longest ago first; ties in table order from one past the slot
   * picked last (a fixed tie order would favour the low slots for ever).
   * (last_included, rank) orders the candidates strictly (ranks differ), so
   * the first `slots` of them in that order are kept in one pass, sorted by
   * insertion: picked[0..np) in the order they are carried. */
  uint8_t cand[UWB_SR_MAX_NEIGHBOURS], picked[UWB_SR_MAX_SLOTS], picked_rank[UWB_SR_MAX_SLOTS];
  uint32_t picked_inc[UWB_SR_MAX_SLOTS];
  unsigned nc = 0, np = 0;
  uint32_t cand_bits = 0;
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i)
    if ((sr->nb_fresh >> i) & 1u && sr->nb_id[i] != UWB_SR_NO_ID) {
      cand[nc++] = (uint8_t)i;
      cand_bits |= (uint32_t)1 << i;
    }
  for (unsigned c = 0; c < nc; ++c) {
    const unsigned i = cand[c];
    const uint32_t inc = sr->nb_included[i];
    const uint8_t rank = (uint8_t)((i + UWB_SR_MAX_NEIGHBOURS - sr->cursor) % UWB_SR_MAX_NEIGHBOURS);
    unsigned j = np;
    if (np == UWB_SR_MAX_SLOTS) { /* full: it must come before the last kept, which it then replaces */
      if (!(inc < picked_inc[np - 1u] || (inc == picked_inc[np - 1u] && rank < picked_rank[np - 1u]))) continue;
      j = np - 1u;
    } else {
      ++np;
    }
    for (; j > 0u && (inc < picked_inc[j - 1u] || (inc == picked_inc[j - 1u] && rank < picked_rank[j - 1u])); --j) {
      picked[j] = picked[j - 1u];
      picked_inc[j] = picked_inc[j - 1u];
      picked_rank[j] = picked_rank[j - 1u];
    }
    picked[j] = (uint8_t)i;
    picked_inc[j] = inc;
    picked_rank[j] = rank;
  }
  const uint32_t frame_no = sr->frames + 1u; /* this frame's number (>= 1) */
  const unsigned last_pick = np > 0u ? picked[np - 1u] : sr->cursor + UWB_SR_MAX_NEIGHBOURS - 1u;
  for (unsigned k = 0; k < np; ++k) {
    const unsigned i = picked[k];
    const uwb_sr_neighbour_t *n = &sr->nb[i];
    f.rx[k].id = sr->nb_id[i];
    f.rx[k].seq = n->prev_seq;
    f.rx[k].rx_ts = n->prev_rx_ts;
  }
  f.n_rx = (uint8_t)np;
  const size_t trailer = sr->key ? UWB_AUTH_TRAILER_BYTES : 0u;
  const size_t need = UWB_SR_HEADER_BYTES + (size_t)f.n_rx * UWB_SR_ENTRY_BYTES + trailer;
  if (cap < need) return UWB_SR_ERR_LENGTH;
  const int body = uwb_sr_encode(&f, buf, cap);
  if (body < 0) return body;
  int len = body;
  if (sr->key) {
    const uint32_t ctr = uwb_auth_tx_next(&sr->auth_tx);
    len = uwb_auth_seal(sr->key, buf, (size_t)body, cap, ctr, 0u);
    if (len < 0) return len;
  }
  /* Committed: the carried entries are served, every neighbour waits for its next frame. */
  for (unsigned k = 0; k < np; ++k) sr->nb_included[picked[k]] = frame_no;
  /* An entry is useful in our first frame after the neighbour's frame only:
   * the neighbour pairs it with the frame of ours it heard before its own,
   * and this one now comes after. Not carried now = not carried for it.
   * (Every fresh entry in the table was a candidate; the fresh bit of a
   * free slot is never read: slot_for clears the entry it hands out.) */
  sr->nb_fresh &= ~cand_bits;
  sr->last_heard_with_entries = sr->heard_with_entries;
  sr->last_quoted = sr->quoted;
  sr->heard_with_entries = 0u;
  sr->quoted = 0u;
  if (sr->room_settle > 0u) --sr->room_settle;
  sr->cursor = (uint16_t)((last_pick + 1u) % UWB_SR_MAX_NEIGHBOURS);
  const unsigned h = sr->frames % UWB_SR_TX_HISTORY;
  sr->tx[h].seq = f.seq;
  sr->tx[h].valid = 1u;
  sr->tx[h].tx_ts = f.tx_ts;
  sr->tx[h].x_m = me->x_m;
  sr->tx[h].y_m = me->y_m;
  sr->frames = frame_no;
  ++sr->seq;
  ++sr->counts.frames_built;
  return len;
}

static int tx_lookup(const uwb_sr_t *sr, uint8_t seq, unsigned *slot) {
  for (unsigned i = 0; i < UWB_SR_TX_HISTORY; ++i)
    if (sr->tx[i].valid && sr->tx[i].seq == seq) {
      *slot = i;
      return 1;
    }
  return 0;
}

void uwb_sr_anchor_now(const uwb_sr_range_t *r, float self_x_m, float self_y_m, float *anchor_x_m, float *anchor_y_m) {
  *anchor_x_m = r->at_peer_x_m + (self_x_m - r->at_self_x_m);
  *anchor_y_m = r->at_peer_y_m + (self_y_m - r->at_self_y_m);
}

int uwb_sr_dstwr(uint64_t tp, uint64_t rr, uint64_t tf, uint64_t rp, uint64_t tr, uint64_t rf,
                 float antenna_delay_ticks, float *range_m, float *drift_ppm) {
  const uint64_t ra = ticks_diff(rr, tp), da = ticks_diff(tf, rr);
  const uint64_t rb = ticks_diff(rf, tr), db = ticks_diff(tr, rp);
  if (ra == 0u || da == 0u || rb == 0u || db == 0u || ra >= UWB_SR_MAX_INTERVAL_TICKS ||
      da >= UWB_SR_MAX_INTERVAL_TICKS || rb >= UWB_SR_MAX_INTERVAL_TICKS || db >= UWB_SR_MAX_INTERVAL_TICKS)
    return -1;
  const int64_t a = (int64_t)ra - (int64_t)db, b = (int64_t)rb - (int64_t)da;
  if (a > UWB_SR_MAX_SKEW_TICKS || a < -UWB_SR_MAX_SKEW_TICKS || b > UWB_SR_MAX_SKEW_TICKS ||
      b < -UWB_SR_MAX_SKEW_TICKS)
    return -2;
  const int64_t ours = (int64_t)(rb + db);
  const float drift = (float)(a - b) / (float)ours * 1e6f;
  if (drift > UWB_SR_MAX_DRIFT_PPM || drift < -UWB_SR_MAX_DRIFT_PPM) return -2;
  /* Ra Rb - Da Db = Db b + Da a + a b; every product < 2^36 x 2^24 = 2^60. */
  const int64_t num = (int64_t)db * b + (int64_t)da * a + a * b;
  const int64_t den = (int64_t)(ra + rb + da + db);
  const float r = ((float)num / (float)den - antenna_delay_ticks) * (float)UWB_DW_METERS_PER_TICK;
  if (r < -(float)UWB_DSTWR_MAX_NEGATIVE_M) return -3;
  *range_m = r > 0.0f ? r : 0.0f;
  *drift_ppm = drift;
  return 0;
}

static int refuse(uwb_sr_t *sr, int err) {
  switch (err) {
    case UWB_SR_ERR_LENGTH: ++sr->counts.err_length; break;
    case UWB_SR_ERR_TYPE: ++sr->counts.err_type; break;
    case UWB_SR_ERR_FIELD: ++sr->counts.err_field; break;
    case UWB_SR_ERR_IMPLAUSIBLE: ++sr->counts.err_implausible; break;
    case UWB_SR_ERR_SELF: ++sr->counts.err_self; break;
    case UWB_SR_ERR_FORGED: ++sr->counts.err_forged; break;
    case UWB_SR_ERR_REPLAYED: ++sr->counts.err_replayed; break;
    case UWB_SR_ERR_TABLE_FULL: ++sr->counts.err_table_full; break;
    case UWB_SR_ERR_DUPLICATE: ++sr->counts.err_duplicate; break;
    default: ++sr->counts.err_field; break;
  }
  return err;
}

/* The table slot of `id`, or a new one (-1: full): the first free slot,
 * else the entry silent for longest if that is more than two periods. */
static int slot_for(uwb_sr_t *sr, uint16_t id, uint32_t now_ms) {
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i)
    if (sr->nb_id[i] == id) return (int)i;
  int pick = -1;
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS && pick < 0; ++i)
    if (sr->nb_id[i] == UWB_SR_NO_ID) pick = (int)i;
  if (pick < 0) { /* full: every slot holds a neighbour */
    uint32_t oldest = 0; /* nb_heard_ms[pick] */
    for (unsigned j = 0; j < UWB_SR_MAX_NEIGHBOURS; ++j) {
      const uint32_t heard = sr->nb_heard_ms[j];
      if ((uint32_t)(now_ms - heard) > 2u * sr->period_ms && (pick < 0 || (int32_t)(heard - oldest) < 0)) {
        pick = (int)j;
        oldest = heard;
      }
    }
    if (pick < 0) return -1;
  }
  memset(&sr->nb[pick], 0, sizeof sr->nb[pick]);
  sr->nb_heard_ms[pick] = 0u; /* 0 until the frame is taken (uwb_sr_receive) */
  sr->nb_included[pick] = 0u;
  sr->nb_fresh &= ~((uint32_t)1 << pick);
  sr->nb_id[pick] = id;
  return pick;
}

int uwb_sr_receive(uwb_sr_t *sr, const uint8_t *buf, size_t len, uint64_t rx_ts, uint32_t now_ms,
                   uwb_sr_range_t *out) {
  return uwb_sr_receive_opened(sr, buf, len, NULL, rx_ts, now_ms, out);
}

int uwb_sr_receive_opened(uwb_sr_t *sr, const uint8_t *buf, size_t len, const uwb_sr_opened_t *opened, uint64_t rx_ts,
                          uint32_t now_ms, uwb_sr_range_t *out) {
  if (sr == NULL || buf == NULL || out == NULL) return UWB_SR_ERR_ARG;
  age_table(sr, now_ms);
  size_t body = len;
  uint32_t ctr = 0;
  if (sr->key) {
    if (len < UWB_SR_HEADER_BYTES + UWB_AUTH_TRAILER_BYTES) return refuse(sr, UWB_SR_ERR_LENGTH);
    /* Length and type before the MAC: what is not ours costs no SipHash. */
    if (buf[0] != UWB_SR_FRAME_TYPE) return refuse(sr, UWB_SR_ERR_TYPE);
    int b;
    if (opened != NULL) {
      b = opened->rc;
      ctr = opened->ctr;
    } else {
      b = uwb_auth_open(sr->key, buf, len, 0u, &ctr);
    }
    if (b < 0) return refuse(sr, b == UWB_AUTH_ERR_FORGED ? UWB_SR_ERR_FORGED : UWB_SR_ERR_LENGTH);
    body = (size_t)b;
  }
  uwb_sr_frame_t f; /* its header: of the entries only ours is read, below */
  int entry = -1;
  const int rc = decode_checked(buf, body, sr->my_id, &f, &entry);
  if (rc < 0) return refuse(sr, rc);
  if (f.sender_id == sr->my_id) return refuse(sr, UWB_SR_ERR_SELF);
  if (uwb_plausible_state(&sr->plausible, f.state.x_m, f.state.y_m, f.state.pxx_m2, f.state.pxy_m2,
                          f.state.pyy_m2) != 0)
    return refuse(sr, UWB_SR_ERR_IMPLAUSIBLE);
  const int slot = slot_for(sr, f.sender_id, now_ms);
  if (slot < 0) return refuse(sr, UWB_SR_ERR_TABLE_FULL);
  uwb_sr_neighbour_t *n = &sr->nb[slot];
  if (sr->key) {
    if (uwb_replay_check(&n->replay, ctr) != 0) {
      sr->age_left_ms = 0u; /* a new entry refused here keeps nb_heard_ms 0: the ages are checked at the next call */
      return refuse(sr, UWB_SR_ERR_REPLAYED);
    }
    uwb_replay_accept(&n->replay, ctr);
  } else if (n->have_prev && n->prev_seq == f.seq && n->prev_tx_ts == f.tx_ts) {
    return refuse(sr, UWB_SR_ERR_DUPLICATE);
  }
  ++sr->counts.rx_ok;
  int result = 0;
  uint8_t entry_seq = 0;   /* our entry (decode lets one entry per id through): the frame of ours it names */
  uint64_t entry_rx = 0;   /* and when the sender heard it (its clock) */
  if (entry >= 0) {
    const uint8_t *e = buf + UWB_SR_HEADER_BYTES + (unsigned)entry * UWB_SR_ENTRY_BYTES;
    entry_seq = e[2];
    entry_rx = get_u40(e + 3);
  }
  unsigned tr_slot = 0;
  const int have_tr = entry >= 0 && tx_lookup(sr, entry_seq, &tr_slot);
  const uint64_t tr = have_tr ? sr->tx[tr_slot].tx_ts : 0u;
  if (f.n_rx > 0u && sr->heard_with_entries < UINT16_MAX) ++sr->heard_with_entries;
  if (have_tr && sr->quoted < UINT16_MAX) ++sr->quoted;
  /* A frame with a free slot that quotes none of ours: its sender heard no frame of ours since its last. */
  if (have_tr) sr->unquoted_with_room = 0u;
  else if (f.n_rx > 0u && f.n_rx < UWB_SR_MAX_SLOTS && sr->room_settle == 0u && sr->unquoted_with_room < UINT16_MAX)
    ++sr->unquoted_with_room;
  if (entry < 0) {
    ++sr->counts.no_entry;
  } else if (!n->have_prev) {
    ++sr->counts.no_previous;
  } else if (!have_tr) {
    ++sr->counts.stale_tx;
  } else {
    float r = 0.0f, drift = 0.0f;
    int d = uwb_sr_dstwr(n->prev_tx_ts, entry_rx, f.tx_ts, n->prev_rx_ts, tr, rx_ts & UWB_DW_TICKS_MASK,
                         sr->antenna_delay_ticks, &r, &drift);
    if (d == -1 && n->have_older) /* a late entry: our frame went out after its previous one arrived */
      d = uwb_sr_dstwr(n->older_tx_ts, entry_rx, f.tx_ts, n->older_rx_ts, tr, rx_ts & UWB_DW_TICKS_MASK,
                       sr->antenna_delay_ticks, &r, &drift);
    if (d == -1) {
      ++sr->counts.bad_order;
    } else if (d == -2) {
      ++sr->counts.bad_drift;
    } else if (d < 0 || uwb_plausible_range(&sr->plausible, r) != 0) {
      ++sr->counts.bad_range;
    } else {
      out->peer_id = f.sender_id;
      out->range_m = r;
      out->drift_ppm = drift;
      out->peer = f.state;
      /* The peer at our frame's instant, Rr in its clock: between its latest
       * frame before this one (F1, or in a late entry the frame after F1) and
       * this one. Rr lies in that interval when the stamps are consistent. */
      const uint64_t since = ticks_diff(entry_rx, n->prev_tx_ts), span = ticks_diff(f.tx_ts, n->prev_tx_ts);
      out->at_peer_x_m = f.state.x_m;
      out->at_peer_y_m = f.state.y_m;
      if (span > 0u && since <= span) {
        const float w = (float)since / (float)span;
        out->at_peer_x_m = n->prev_x_m + w * (f.state.x_m - n->prev_x_m);
        out->at_peer_y_m = n->prev_y_m + w * (f.state.y_m - n->prev_y_m);
      }
      out->at_self_x_m = sr->tx[tr_slot].x_m;
      out->at_self_y_m = sr->tx[tr_slot].y_m;
      out->age_s = (float)ticks_diff(rx_ts & UWB_DW_TICKS_MASK, tr) / (float)UWB_DW_TICKS_PER_S;
      n->drift_ppm = drift;
      ++sr->counts.ranges;
      result = 1;
    }
  }
  n->have_older = n->have_prev;
  n->older_tx_ts = n->prev_tx_ts;
  n->older_rx_ts = n->prev_rx_ts;
  n->have_prev = 1u;
  n->period_ms = f.period_ms;
  sr->nb_fresh |= (uint32_t)1 << slot;
  n->prev_seq = f.seq;
  n->prev_tx_ts = f.tx_ts;
  n->prev_rx_ts = rx_ts & UWB_DW_TICKS_MASK;
  n->prev_x_m = f.state.x_m;
  n->prev_y_m = f.state.y_m;
  sr->nb_heard_ms[slot] = now_ms;
  return result;
}

uint64_t uwb_sr_next_tx(uwb_sr_t *sr, uint64_t last_tx_ts, uint64_t guard_ticks, uint32_t rnd) {
  const uint64_t ticks_per_ms = (uint64_t)(UWB_DW_TICKS_PER_S / 1000.0);
  const uint64_t period = (uint64_t)sr->period_ms * ticks_per_ms;
  const uint64_t proposal = (last_tx_ts + period) & UWB_DW_TICKS_MASK;
  /* Predicted arrivals as offsets from the window start, proposal - period / 2. */
  const uint64_t w0 = (proposal - period / 2u) & UWB_DW_TICKS_MASK;
  uint64_t at[UWB_SR_MAX_NEIGHBOURS];
  unsigned n = 0;
  int conflict = 0;
  for (unsigned i = 0; i < UWB_SR_MAX_NEIGHBOURS; ++i) {
    const uwb_sr_neighbour_t *nb = &sr->nb[i];
    if (sr->nb_id[i] == UWB_SR_NO_ID || !nb->have_prev) continue;
    const uint64_t p = (uint64_t)nb->period_ms * ticks_per_ms;
    if (p == 0u) continue;
    /* Its arrivals prev + k p; the first at or after the window start. */
    const uint64_t since = ticks_diff(w0, nb->prev_rx_ts);
    if (since > 4u * p) continue; /* unheard for long: no prediction */
    uint64_t r = since; /* since % p: since <= 4 p, so at most four subtractions */
    while (r >= p) r -= p;
    uint64_t off = r == 0u ? 0u : p - r; /* (p - since % p) % p: offset in the window of its next arrival */
    for (; off < period && n < UWB_SR_MAX_NEIGHBOURS; off += p) {
      at[n++] = off;
      const uint64_t mid = period / 2u;
      if ((off > mid ? off - mid : mid - off) < guard_ticks) conflict = 1;
    }
  }
  /* Our frames unheard although neighbours were talking: four frames with
   * entries over the period before our last and none quoting us, or four
   * frames with a free slot in a row that did not quote us, over any number
   * of periods (at a colliding start few frames are decoded in a period).
   * A full frame that leaves us out says nothing: the rotation may have. */
  if ((sr->last_heard_with_entries >= 4u && sr->last_quoted == 0u) || sr->unquoted_with_room >= 4u) conflict = 1;
  if (!conflict) return proposal;
  /* The new phase gets its own evidence: none until our next two frames are
   * built (one period for the moved frame to go out, one for the frames that
   * quote it to come back). */
  sr->unquoted_with_room = 0u;
  sr->room_settle = 2u;
  for (unsigned i = 1; i < n; ++i) { /* insertion sort: at most the table's size */
    const uint64_t v = at[i];
    unsigned j = i;
    for (; j > 0u && at[j - 1u] > v; --j) at[j] = at[j - 1u];
    at[j] = v;
  }
  uint64_t best_lo = 0, best_len = period; /* an empty window: all of it */
  if (n > 0u) {
    best_lo = 0;
    best_len = at[0];
    for (unsigned i = 0; i + 1u <= n; ++i) {
      const uint64_t lo = at[i], hi = i + 1u < n ? at[i + 1u] : period;
      if (hi - lo > best_len) {
        best_lo = lo;
        best_len = hi - lo;
      }
    }
  }
  const uint64_t pick = best_lo + best_len / 4u + (uint64_t)(((double)rnd / 4294967296.0) * (double)(best_len / 2u));
  ++sr->counts.moves;
  return (w0 + pick) & UWB_DW_TICKS_MASK;
}
