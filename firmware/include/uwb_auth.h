/* Authentication of peer frames (issue 24): SipHash-2-4 under a 128-bit swarm
 * key, a per-sender 32-bit frame counter with a replay window, and the reply
 * binding that makes every frame of an exchange fresh. Shared by the Crazyflie
 * firmware (deck B) and the simulator (src/radio), plain C11, no malloc.
 *
 * ---- API in one screen ----
 *   uwb_auth_key_t key;  uwb_auth_key_from_bytes(&key, bytes16);
 *   Sender, for each frame: the frame kind's codec writes header + body into
 *   buf (uwb_twr_frames.h, uwb_peer_msg.h: body_len bytes), then
 *     int n = uwb_auth_seal(&key, buf, body_len, cap, ctr, reply_to);
 *   appends the trailer (counter, tag): n = body_len + UWB_AUTH_TRAILER_BYTES
 *   bytes go on air. ctr = the sender's next counter (uwb_auth_tx_next:
 *   every frame a new value, never 0, never reused: persist a reservation,
 *   below), reply_to = the counter of the frame this one answers (Answer ->
 *   its Poll's, Final/REQ_B -> its Answer's, Report -> its REQ_B's; 0 for a
 *   Poll, which answers nothing).
 *   Receiver:
 *     uint32_t ctr;
 *     int body = uwb_auth_open(&key, buf, len, reply_to, &ctr);
 *   body > 0: the tag is right (for that reply_to: the counter of the frame of
 *   ours it must answer, or 0 for a Poll); decode buf[0 .. body) with the
 *   kind's decoder. UWB_AUTH_ERR_FORGED: wrong key, altered byte, forged
 *   sender id (the ids are in the header the tag covers), or a reply to
 *   another frame than ours (a replayed answer). Then, per sender,
 *     uwb_replay_check(&win[sender], ctr)   0 fresh, UWB_AUTH_ERR_REPLAYED
 *     uwb_replay_accept(&win[sender], ctr)  after a good tag only
 *   (the firmware checks the tag first, so the reasons it counts are exact:
 *   a frame with a wrong tag is forged whatever its counter says).
 *   uwb_auth_peek_ctr() reads a frame's counter without checking anything.
 *
 * ---- What the tag covers ----
 *   tag = SipHash-2-4(key, ctr (4 B LE) || reply_to (4 B LE) || buf[0 .. body_len))
 * and buf starts with the frame's type byte (kind and wire version) and the
 * sender/destination ids, so the MAC covers its bytes, both ids, its counter
 * and the frame it answers. The trailer on air is ctr (4 B LE) then the 8
 * bytes of the SipHash output, little-endian. It replaces the CRC-16 frames
 * carried before: the DW1000 checks its FCS over the air, the tag end to end
 * (the SPI bus included; a frame corrupted on the bus after its FCS passed is
 * counted as forged, since nothing can tell the two apart).
 *
 * ---- Counters, replay window, reboot ----
 * Each sender counts every frame it sends (all kinds, one counter). A
 * receiver keeps per peer the highest counter accepted and a 32-bit bitmap of
 * the 32 counters up to it (RFC 4303's window): a counter already seen or
 * more than 32 below the highest is a replay. 8 bytes per peer, bounded.
 * A rebooted sender rejoins because its counter never goes back: the driver
 * keeps a reservation in persistent storage (uwb_auth_tx_t.limit; the
 * counter stops at it until the reservation is extended, written before it
 * is used), so after a reboot it starts above anything it sent before, and
 * its peers' windows accept it at once. A rebooted receiver starts with
 * empty windows and takes the first counter it hears from each peer; a
 * replayed old frame can then pass the window once, but every frame that
 * completes an exchange (Answer, Final, REQ_B, Report) is bound by reply_to
 * to a frame the receiver itself just sent with a counter it never used
 * before, so its tag fails: only an old Poll can be accepted once after the
 * receiver's reboot (it carries the slot phase and a pairwise REQ_A, which
 * nothing applies without the bound REQ_B).
 *
 * ---- Cost ----
 * SipHash-2-4 of an m-byte frame: (m + 8) / 8 + 1 compression blocks of 2
 * rounds plus 4 final rounds, 64-bit add/rotate/xor on 32-bit registers.
 * Measured figures: docs/security.md "On the drone". */
#ifndef UWB_AUTH_H
#define UWB_AUTH_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define UWB_AUTH_KEY_BYTES 16u
#define UWB_AUTH_CTR_BYTES 4u
#define UWB_AUTH_TAG_BYTES 8u
#define UWB_AUTH_TRAILER_BYTES (UWB_AUTH_CTR_BYTES + UWB_AUTH_TAG_BYTES) /* 12 */
#define UWB_AUTH_WINDOW 32u /* replay window: counters accepted up to this far below the highest */
/* Counters the driver reserves at a time in persistent storage (one write
 * per 65,536 frames sent and one per boot). */
#define UWB_AUTH_CTR_RESERVE 65536u

/* Errors (< 0), distinct from the codecs' UWB_PEER_MSG_ERR_* (-1 .. -8). */
enum {
  UWB_AUTH_ERR_ARG = -20,      /* NULL pointer */
  UWB_AUTH_ERR_SHORT = -21,    /* open: shorter than a trailer plus one byte; seal: cap too small */
  UWB_AUTH_ERR_FORGED = -22,   /* open: tag mismatch */
  UWB_AUTH_ERR_REPLAYED = -23, /* replay window: counter seen already, 0, or too old */
  UWB_AUTH_ERR_COUNTER = -24   /* seal: counter 0 (never used), or the sender's reservation is used up */
};

typedef struct {
  uint64_t k0, k1; /* key bytes 0..7 and 8..15, little-endian (SipHash's k0, k1) */
} uwb_auth_key_t;

void uwb_auth_key_from_bytes(uwb_auth_key_t *key, const uint8_t bytes[UWB_AUTH_KEY_BYTES]);

/* SipHash-2-4 (Aumasson, Bernstein 2012), 64-bit output; incremental so a
 * frame is never copied (small stack: 48 bytes of state). */
typedef struct {
  uint64_t v0, v1, v2, v3;
  uint64_t tail;   /* bytes of the current word not yet compressed */
  uint32_t len;    /* message bytes so far (only len mod 256 enters) */
} uwb_siphash_t;

void uwb_siphash_init(uwb_siphash_t *s, const uwb_auth_key_t *key);
void uwb_siphash_update(uwb_siphash_t *s, const uint8_t *data, size_t len);
uint64_t uwb_siphash_final(const uwb_siphash_t *s);
uint64_t uwb_siphash24(const uwb_auth_key_t *key, const uint8_t *data, size_t len);

/* Append ctr and the tag behind buf[0 .. body_len). Returns the frame length
 * (body_len + UWB_AUTH_TRAILER_BYTES) or an error; buf untouched on error. */
int uwb_auth_seal(const uwb_auth_key_t *key, uint8_t *buf, size_t body_len, size_t cap, uint32_t ctr,
                  uint32_t reply_to);

/* Check the tag of a len-byte frame for reply_to. Returns the body length
 * (> 0) and the frame's counter in *ctr, or an error (*ctr untouched). */
int uwb_auth_open(const uwb_auth_key_t *key, const uint8_t *buf, size_t len, uint32_t reply_to, uint32_t *ctr);

/* The counter field of a len-byte frame (0 if too short); not authenticated. */
uint32_t uwb_auth_peek_ctr(const uint8_t *buf, size_t len);

/* Short identifier of a key that says nothing about it (the ground tool
 * compares it with the drone's log variable uwbB.keyId): the low 32 bits of
 * SipHash-2-4 over the ASCII text "uwbB key id"; 0 for the all-zero key. */
uint32_t uwb_auth_key_id(const uwb_auth_key_t *key);

/* ---- sender ---- */
typedef struct {
  uint32_t next;  /* counter of the next frame (>= 1) */
  uint32_t limit; /* first counter not reserved: frames stop at it (the driver extends it) */
} uwb_auth_tx_t;

/* The next counter (and advance), or 0 when next has reached limit (the
 * caller sends nothing and counts it). */
uint32_t uwb_auth_tx_next(uwb_auth_tx_t *tx);

/* ---- receiver: one per peer ---- */
typedef struct {
  uint32_t last; /* highest counter accepted; 0: none yet */
  uint32_t seen; /* bit i: counter last - i accepted */
} uwb_replay_t;

int uwb_replay_check(const uwb_replay_t *w, uint32_t ctr);
void uwb_replay_accept(uwb_replay_t *w, uint32_t ctr);

const char *uwb_auth_strerror(int err);

#ifdef __cplusplus
}
#endif

#endif /* UWB_AUTH_H */
