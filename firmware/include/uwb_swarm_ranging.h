/* Broadcast swarm ranging (issue 23, SPEC 9.1), after the protocol of Shan et
 * al. (SEU-NetSI, "Ultra-wideband swarm ranging", INFOCOM 2021): every drone
 * broadcasts one frame per period; the frame carries its own TX timestamp
 * (a delayed transmission, so the time is known before the frame leaves), the
 * RX timestamps of the neighbours' latest frames it heard, and the sender's
 * position estimate and 2x2 covariance. Every pair gets double-sided TWR
 * ranges from consecutive frames, at both ends. Shared by the Crazyflie
 * firmware and the simulator (src/radio/airtime/), plain C11, no malloc.
 *
 * ---- The exchange, seen from receiver B of A's frames ----
 *   A: frame F1 sent at Tp (A's clock)  -> B hears it at Rp (B's clock)
 *   B: frame m  sent at Tr (B's clock)  -> A hears it at Rr (A's clock)
 *   A: frame F2 sent at Tf, carrying Rr -> B hears it at Rf
 *   Ra = Rr - Tp, Da = Tf - Rr (A's clock), Rb = Rf - Tr, Db = Tr - Rp (B's)
 *   ToF = (Ra Rb - Da Db) / (Ra + Rb + Da + Db)      (asymmetric DS-TWR)
 * The formula cancels the first-order clock offset of the two crystals, so
 * the long, unequal reply delays of a broadcast period (tens of ms) cost
 * only the second-order term. It is evaluated exactly in integers as
 * ToF = (Db b + Da a + a b) / (Ra + Rb + Da + Db) with a = Ra - Db and
 * b = Rb - Da (both a few microseconds), so no product leaves int64 however
 * long the period. The relative drift of the two clocks falls out of the same
 * stamps, (Tf - Tp) / (Rf - Rp) - 1 = (a - b) / (Rb + Db); it is reported
 * with every range and a pair whose stamps imply more than
 * UWB_SR_MAX_DRIFT_PPM is refused (inconsistent stamps, not a crystal).
 * The range's instant is Tr, B's own frame: to first order in the motion,
 * ToF = [Db (tof_m + tof_F2) + Da (tof_F1 + tof_m)] / (2 (Da + Db)), whose
 * legs fly at Tr - Db, Tr and Tr + Da, weighted to Tr exactly. By the time
 * it is fused that instant is Rb (half a period or more) in the past, and
 * F2 carries A's estimate at Tf. So the range comes with the two estimates
 * of its instant: A's, interpolated between its frame before F2 and F2 at
 * Rr (A's clock), and B's own, the one B's frame m carried. A filter at a
 * later state fuses it against the anchor peer + (own estimate now - own
 * estimate then) (uwb_sr_anchor_now): the range compared with the estimates
 * of its own instant, the correction applied to the state now.
 * A does the same with B's next frame, so each received frame that carries
 * an entry for the receiver's own latest frame gives one range. F1 must have
 * reached B before B sent m; when A heard m only after sending another frame
 * (a late entry: A processes frames some time after they arrive), B's latest
 * frame of A came after m, so B pairs the entry with the frame of A before
 * it: each neighbour keeps its last two frames.
 *
 * ---- Frame (type 0xB8, wire version 3 like uwb_twr_frames.h) ----
 *   0 type | 1..2 sender id (u16 LE) | 3 seq (u8) | 4..8 tx_ts (u40 LE) |
 *   9..10 period_ms (u16) | 11..30 x, y, pxx, pxy, pyy (float32 LE) |
 *   31 n_rx | then n_rx entries of 8 B: id (u16 LE), seq (u8), rx_ts (u40 LE)
 *   followed by the 12-byte trailer of uwb_auth.h (counter, SipHash-2-4 tag
 *   with reply_to = 0: a broadcast answers no frame in particular; the
 *   counter and the per-sender replay window make a resent frame fail).
 *   With the trailer, 10 entries fit the DW1000's 125-byte payload
 *   (32 + 10 x 8 + 12 = 124 B). Ids are 16 bits so that swarms beyond 256
 *   drones in the simulator never confuse two neighbours.
 *
 * ---- Which neighbours a frame carries (the rotation) ----
 * Only a neighbour heard since our previous frame is useful (its entry
 * names its latest frame, which its next frame will follow). When more such
 * neighbours are waiting than the 10 slots, the ones included longest ago go
 * first (ties in table order from one past the slot picked last), so every
 * neighbour heard every period is carried in a share slots / neighbours of the frames, counts differing
 * by at most one, and never waits more than ceil(neighbours / slots) frames.
 *
 * ---- Table ----
 * At most UWB_SR_MAX_NEIGHBOURS entries (static). A neighbour not heard for
 * age_ms (local time) is dropped at the next uwb_sr_build or receive. A new
 * sender when the table is full takes the slot of an entry not heard for
 * more than two of our periods; otherwise it is refused and counted
 * (table_full): a stable set keeps ranging, where evicting a live neighbour
 * for each newcomer would leave nobody with the two consecutive frames a
 * range needs.
 *
 * ---- API in one screen ----
 *   uwb_sr_t sr;  uwb_sr_init(&sr, my_id, period_ms, age_ms, key_or_NULL);
 *   every period: n = uwb_sr_build(&sr, tx_ts, now_ms, &my_state, buf, cap);
 *                 (tx_ts: the delayed TX time the radio is programmed with)
 *   every frame:  rc = uwb_sr_receive(&sr, buf, len, rx_ts, now_ms, &range);
 *                 rc 1: range filled; 0: frame taken, no range this time;
 *                 < 0: refused (UWB_SR_ERR_*, counted in sr.counts). */
#ifndef UWB_SWARM_RANGING_H
#define UWB_SWARM_RANGING_H

#include <stddef.h>
#include <stdint.h>

#include "uwb_auth.h"
#include "uwb_peer_msg.h"

#ifdef __cplusplus
extern "C" {
#endif

#define UWB_SR_FRAME_TYPE 0xB8u
#define UWB_SR_HEADER_BYTES 32u /* up to and including n_rx */
#define UWB_SR_ENTRY_BYTES 8u
#define UWB_SR_MAX_SLOTS 10u    /* (125 - 12 - 32) / 8 */
#define UWB_SR_MAX_BODY_BYTES (UWB_SR_HEADER_BYTES + UWB_SR_MAX_SLOTS * UWB_SR_ENTRY_BYTES) /* 112 */
#define UWB_SR_MAX_FRAME_BYTES (UWB_SR_MAX_BODY_BYTES + UWB_AUTH_TRAILER_BYTES)            /* 124 */
#ifndef UWB_SR_MAX_NEIGHBOURS
#define UWB_SR_MAX_NEIGHBOURS 32u /* at most 32: uwb_sr_t.nb_fresh has a bit per slot */
#endif
#define UWB_SR_TX_HISTORY 4u      /* our own recent frames whose TX time a neighbour may quote */
#define UWB_SR_NO_ID 0xFFFFu      /* never a drone's id */
#define UWB_SR_MAX_DRIFT_PPM 100.0f
/* Longest interval between two stamps of one range (2^36 ticks, 1.08 s): a
 * longer gap is a missed frame, not an exchange. */
#define UWB_SR_MAX_INTERVAL_TICKS ((uint64_t)1 << 36)
/* |Ra - Db|, |Rb - Da| above this (2^24 ticks, 263 us: 79 km of flight or
 * 245 ppm over the longest interval) are inconsistent stamps. */
#define UWB_SR_MAX_SKEW_TICKS ((int64_t)1 << 24)
#define UWB_SR_MIN_PERIOD_MS 5u
#define UWB_SR_MAX_PERIOD_MS 1000u
/* The drone wakes this long before its frame's programmed instant and its
 * DW1000 does not receive in between (deck B, uwb_peer_twr.h): part of the
 * guard every frame needs clear of the others. */
#define UWB_SR_TX_LEAD_US 1300u
/* uwb_sr_period_ms's floor: SEU-NetSI's firmware bounds its ranging period
 * below by 20 ms (RANGING_PERIOD_MIN); below it every neighbour's frame costs
 * the MCU more often than a filter needs ranges (and the simulator's 20 ms
 * from a frame to its receiver's processing would exceed the period). */
#define UWB_SR_AUTO_MIN_PERIOD_MS 20u

enum {
  UWB_SR_ERR_ARG = -40,        /* NULL pointer, bad configuration */
  UWB_SR_ERR_LENGTH = -41,     /* shorter than the header, or length != header + n_rx entries (+ trailer) */
  UWB_SR_ERR_TYPE = -42,       /* not a swarm-ranging frame */
  UWB_SR_ERR_FIELD = -43,      /* n_rx > slots, period out of range, non-finite float, sender id invalid, duplicate entry */
  UWB_SR_ERR_IMPLAUSIBLE = -44,/* uwb_plausible_state refused the estimate / covariance */
  UWB_SR_ERR_SELF = -45,       /* the frame claims our own id */
  UWB_SR_ERR_FORGED = -46,     /* authentication tag wrong */
  UWB_SR_ERR_REPLAYED = -47,   /* counter already seen from this sender */
  UWB_SR_ERR_TABLE_FULL = -48, /* a new sender and no slot free: frame not used */
  UWB_SR_ERR_DUPLICATE = -49   /* same seq as the previous frame of this sender (auth off) */
};

/* Why a frame that was taken gave no range (counted, not errors). */
typedef struct {
  uint32_t rx_ok;          /* frames taken */
  uint32_t err_length, err_type, err_field, err_implausible, err_self, err_forged, err_replayed, err_table_full,
      err_duplicate;
  uint32_t ranges;         /* ranges produced */
  uint32_t no_entry;       /* the frame carried no entry for us (rotation, or it missed our frame) */
  uint32_t no_previous;    /* first frame of this sender, or its previous one was missed */
  uint32_t stale_tx;       /* the entry quotes a frame of ours no longer in the TX history */
  uint32_t bad_order;      /* intervals out of order or too long (a missed frame in between) */
  uint32_t bad_drift;      /* stamps imply a drift beyond UWB_SR_MAX_DRIFT_PPM */
  uint32_t bad_range;      /* negative beyond -1 m, or beyond the plausible range */
  uint32_t aged_out;       /* neighbours dropped for silence */
  uint32_t frames_built;
  uint32_t moves;          /* adaptive back-off: our phase moved to a free gap */
} uwb_sr_counts_t;

typedef struct {
  float x_m, y_m, pxx_m2, pxy_m2, pyy_m2;
} uwb_sr_state_t;

/* One neighbour. Its id, the time it was last heard, when our frames last
 * carried its entry and whether it is to be reported are kept apart, in
 * uwb_sr_t.nb_id, nb_heard_ms, nb_included and nb_fresh: a lookup by id, the
 * search for the entry silent longest (a new sender when the table is full),
 * the ageing and the rotation read those compact arrays, not the whole table.
 * The fields are ordered so that an entry pads only two bytes, after
 * period_ms (64 B on the host and the M4). */
typedef struct {
  uint8_t have_prev;     /* prev_* hold its latest frame */
  uint8_t prev_seq;
  uint8_t have_older;    /* older_* hold the frame before (a range may need it: below) */
  uint8_t fused_ever;
  uint16_t period_ms;    /* the period its frames announce (adaptive back-off) */
  uint64_t prev_tx_ts;   /* its clock */
  uint64_t prev_rx_ts;   /* our clock */
  uint64_t older_tx_ts, older_rx_ts;
  float prev_x_m, prev_y_m; /* the estimate its latest frame carried */
  float drift_ppm;       /* its clock relative to ours, from the last range */
  uint32_t last_fused_ms; /* uwb_sr_fuse: when its last range went into the estimator */
  uwb_replay_t replay;
} uwb_sr_neighbour_t;

typedef struct {
  uint16_t my_id;
  uint16_t period_ms, age_ms;
  uint8_t seq;
  uint32_t frames;       /* frames built so far */
  uint16_t cursor;       /* rotation: ties go in table order from this slot */
  const uwb_auth_key_t *key; /* NULL: no trailer (simulator with peer_auth = off) */
  uwb_auth_tx_t auth_tx;
  uwb_plausible_t plausible;
  float antenna_delay_ticks;
  struct {
    uint8_t seq;
    uint8_t valid;
    float x_m, y_m; /* the estimate the frame carried */
    uint64_t tx_ts;
  } tx[UWB_SR_TX_HISTORY];
  uint16_t nb_id[UWB_SR_MAX_NEIGHBOURS]; /* nb[i]'s peer id; UWB_SR_NO_ID: slot i is free */
  uint32_t nb_heard_ms[UWB_SR_MAX_NEIGHBOURS]; /* nb[i]'s last frame taken, local time (0: none yet) */
  uint32_t nb_included[UWB_SR_MAX_NEIGHBOURS]; /* our frame count when we last carried nb[i]'s entry (0: never) */
  uint32_t nb_fresh;     /* bit i: nb[i] heard since our last frame, to be reported */
  uwb_sr_neighbour_t nb[UWB_SR_MAX_NEIGHBOURS];
  /* Ageing without a scan per frame: every neighbour in the table has been
   * silent for at most age_ms - (age_left_ms - 1) at aged_at_ms (the time of
   * the last build or receive), so none can pass age_ms before age_left_ms
   * more milliseconds; the table is scanned only then (0: at the next call). */
  uint32_t aged_at_ms, age_left_ms;
  uint16_t heard_with_entries, quoted; /* since our last frame: frames carrying entries, and quoting a frame of ours */
  uint16_t last_heard_with_entries, last_quoted; /* the same over the period before our last frame */
  uint16_t unquoted_with_room; /* frames with entries and a free slot since one quoted a frame of ours, or since we moved */
  uint16_t room_settle;        /* our frames to build after a move before unquoted_with_room counts again */
  float fuse_tokens;     /* uwb_sr_fuse's bucket (<= UWB_SR_FUSE_BURST) and its last refill */
  uint32_t fuse_ms;
  uwb_sr_counts_t counts;
} uwb_sr_t;

typedef struct {
  uint16_t peer_id;
  float range_m;
  float drift_ppm;       /* peer's clock relative to ours */
  uwb_sr_state_t peer;   /* the estimate and covariance the frame carried */
  /* The two estimates of the range's instant (our frame's TX: header comment):
   * the peer's, interpolated between its frame before this one and this one
   * (this frame's when the stamps do not place the instant between them), and
   * our own, the one our frame carried; and the time from that instant to this
   * frame's reception (Rb, our clock). */
  float at_peer_x_m, at_peer_y_m, at_self_x_m, at_self_y_m;
  float age_s;
} uwb_sr_range_t;

/* The anchor for fusing r against our estimate now (self_x_m, self_y_m):
 * the peer's estimate at the range's instant moved by how much our own
 * estimate moved since, so that the filter's predicted range at its state
 * now is the distance between the two estimates of the range's instant. */
void uwb_sr_anchor_now(const uwb_sr_range_t *r, float self_x_m, float self_y_m, float *anchor_x_m, float *anchor_y_m);

/* Parsed frame (uwb_sr_decode). */
typedef struct {
  uint16_t sender_id;
  uint8_t seq;
  uint64_t tx_ts;
  uint16_t period_ms;
  uwb_sr_state_t state;
  uint8_t n_rx;
  struct {
    uint16_t id;
    uint8_t seq;
    uint64_t rx_ts;
  } rx[UWB_SR_MAX_SLOTS];
} uwb_sr_frame_t;

/* my_id != UWB_SR_NO_ID; period_ms in [UWB_SR_MIN_PERIOD_MS, UWB_SR_MAX_PERIOD_MS];
 * age_ms >= period_ms. key may be NULL (no authentication). 0 or UWB_SR_ERR_ARG. */
int uwb_sr_init(uwb_sr_t *sr, uint16_t my_id, uint16_t period_ms, uint16_t age_ms, const uwb_auth_key_t *key);

/* Our frame for this period: tx_ts the time the radio will send it (our clock,
 * 40 bits), now_ms our local time (ageing). Returns its length or an error. */
int uwb_sr_build(uwb_sr_t *sr, uint64_t tx_ts, uint32_t now_ms, const uwb_sr_state_t *me, uint8_t *buf, size_t cap);

/* A frame heard at rx_ts (our clock). 1: *out holds a range; 0: taken without
 * a range (reason counted); < 0: refused (UWB_SR_ERR_*, counted). */
int uwb_sr_receive(uwb_sr_t *sr, const uint8_t *buf, size_t len, uint64_t rx_ts, uint32_t now_ms,
                   uwb_sr_range_t *out);

/* What uwb_auth_open(key, buf, len, 0, &ctr) returned for a frame: rc and ctr. */
typedef struct {
  int rc;
  uint32_t ctr;
} uwb_sr_opened_t;

/* uwb_sr_receive, with the frame's tag checked by the caller when `opened` is
 * not NULL (the simulator checks each frame once for all its receivers, which
 * hold the same key): *opened must be uwb_auth_open's result for buf and len
 * with sr's key, and the result is then the same as uwb_sr_receive's. Frames
 * refused for their length or type before the check, as there. NULL: checked
 * here (uwb_sr_receive). Without a key, `opened` is not read. */
int uwb_sr_receive_opened(uwb_sr_t *sr, const uint8_t *buf, size_t len, const uwb_sr_opened_t *opened, uint64_t rx_ts,
                          uint32_t now_ms, uwb_sr_range_t *out);

/* Codec without the trailer (body = header + entries). */
int uwb_sr_encode(const uwb_sr_frame_t *f, uint8_t *buf, size_t cap);
int uwb_sr_decode(const uint8_t *buf, size_t len, uwb_sr_frame_t *out);

/* Adaptive back-off (optional; the caller may instead add a random delay to
 * each period): the time (our clock) of our next frame after the one just
 * built at last_tx_ts. Every neighbour sends once per its announced period,
 * so its next arrival is predicted from its last. The next frame goes one
 * period on unless (a) a predicted arrival falls within guard_ticks of it, or
 * (b) our recent frames went unheard (two frames that overlap never hear each
 * other, so only this silence tells): at least 4 frames carrying entries in
 * the period before our last and none quoting a frame of ours, or 4 frames in
 * a row, over any number of periods, with entries and a free slot but none of
 * ours (a full frame may leave us out by rotation; after a move this run
 * counts again only from our second frame on). Then it moves to a point
 * drawn with rnd (uniform 32 bits from the caller) in the middle half of the
 * largest gap between the predicted arrivals within the period centred on the
 * proposal (counted in counts.moves). Call right after uwb_sr_build. */
uint64_t uwb_sr_next_tx(uwb_sr_t *sr, uint64_t last_tx_ts, uint64_t guard_ticks, uint32_t rnd);

/* The fusion cap (the simulator's bcast_fuse_hz, deck B's uwbB.rateHz):
 * whether the range just produced for peer_id goes into the estimator. At
 * most rate_hz a second (a bucket of UWB_SR_FUSE_BURST), and round the
 * neighbours: a peer whose range was fused within the last n / rate_hz s (n
 * neighbours in the table) waits for the others. Without the second rule the
 * bucket locks onto one peer: every neighbour sends once a period, so the
 * first range after each refill comes from the same neighbour period after
 * period, and the filter ranges along one direction to one peer's estimate
 * over and over (docs/ranging.md). With n / rate_hz the n neighbours together
 * ask for rate_hz at most, so a deeper bucket cannot let the ones heard early
 * in each period take every token (with (n - 1) / rate_hz they ask for more,
 * and one of seven starved: test FusionCapGoesRoundTheNeighbours). rate_hz
 * <= 0: every range. 1: fuse it; 0: do not. */
int uwb_sr_fuse(uwb_sr_t *sr, uint16_t peer_id, uint32_t now_ms, float rate_hz);
/* The bucket's depth. With one, a token that comes while no neighbour is due
 * is lost: at 5 ranges a second per pair (N = 32) the filter got 7.4-7.9 of
 * its 10 a second; with three, 9.7 (10.0 and 9.8 at N = 8 and 16). */
#define UWB_SR_FUSE_BURST 3u

/* The period of n_agents drones that all hear each other (the channel-load
 * rule, docs/ranging.md): the shortest that satisfies both
 *  - ALOHA: a range needs three receptions (the peer's frame, ours at the
 *    peer, its next one), each lost to an overlap with probability
 *    1 - exp(-2 N airtime / T) under unslotted access, so a pair's rate
 *    (1/T) exp(-6 N airtime / T) is largest at T = 6 N airtime; a shorter
 *    period loses more ranges to collisions than it adds;
 *  - packing: the back-off keeps every frame guard_us clear of the others
 *    (the lead in which the drone does not receive, and two air times), so N
 *    frames need N x guard_us of the period.
 * Rounded up to a millisecond, within [UWB_SR_AUTO_MIN_PERIOD_MS, UWB_SR_MAX_PERIOD_MS].
 * Full frames at 6.8 Mbps with 128 preamble symbols (314 us) and the drone's
 * 1.93 ms guard: 20 / 31 / 62 / 124 ms at N = 8 / 16 / 32 / 64. */
uint16_t uwb_sr_period_ms(unsigned n_agents, uint32_t airtime_us, uint32_t guard_us);

/* Neighbours in the table. */
unsigned uwb_sr_neighbours(const uwb_sr_t *sr);

/* Range (m) and drift from the six stamps (DS-TWR, header comment); 0 or a
 * negative reason: -1 order/interval, -2 drift, -3 negative range. */
int uwb_sr_dstwr(uint64_t tp, uint64_t rr, uint64_t tf, uint64_t rp, uint64_t tr, uint64_t rf,
                 float antenna_delay_ticks, float *range_m, float *drift_ppm);

#ifdef __cplusplus
}
#endif

#endif /* UWB_SWARM_RANGING_H */
