/* Peer DS-TWR protocol engine of deck B: one instance per radio, all state in
 * uwb_peer_twr_t (nothing file-static), so several instances can run side by
 * side (the host tests join many in one fake air).
 *
 * It talks to the DW1000 only through libdw1000's API on its own dwDevice_t
 * and to the rest of the firmware only through uwb_peer_twr_ops_t. The deck
 * driver calls uwb_peer_twr_handle_interrupt() when the IRQ pin fires and
 * uwb_peer_twr_on_timer() when uwb_peer_twr_next_deadline_us() passes.
 *
 * Exchange (see uwb_peer_msg.h): initiator sends Poll at its slot start,
 * responder answers at once, initiator sends Final as a delayed transmission
 * UWB_FINAL_DELAY_US after receiving the Answer. The responder computes the
 * range and runs the scheme step. Slot phase is shared by listening: a heard
 * Poll from agent j marks the start of slot j.
 *
 * Pairwise (scheme UWB_TWR_SCHEME_PAIRWISE = 4, Luft et al. 2018 through
 * uwb_pairwise.h): the Poll carries the requester's REQ_A, the responder
 * answers with Answer-PW (its gen), the Final is REQ_B, and the responder,
 * after its joint update, sends a fourth frame, the Report, from which the
 * requester applies its half (uwb_twr_frames.h). Both halves reach upstream's
 * Kalman as distance measurements (uwb_range_step_pairwise, the hand-off in
 * firmware/README.md "Pairwise on the drone"). The factors live in a
 * uwb_pw_link_t the caller provides (static storage, no malloc).
 *
 * Authentication (issue 24, uwb_auth.h): every frame is sealed with the swarm
 * key and the next counter, bound to the frame it answers; every frame heard
 * is checked in this order: old wire version (cnt.old_version), length and
 * type (bad_frames), addressed to us and awaited by the exchange in progress
 * (else cnt.unexpected: its reply binding is unknown, so it cannot be
 * checked; Polls are always checked, for the slot phase), tag (cnt.forged),
 * replay window (cnt.replayed), then decode and plausibility
 * (cnt.implausible: an authentic frame with contents no honest peer in the
 * configured area sends, uwb_plausible_t). Without a key the engine does not
 * range (uwb_peer_twr_set_auth).
 *
 * Broadcast (cfg.protocol = UWB_PROTOCOL_BROADCAST, issue 23): instead of the
 * TDMA schedule every agent sends one frame per cfg.period_ms, built and read
 * by the shared swarm-ranging code (uwb_swarm_ranging.h, the simulator's
 * src/radio/airtime/ runs the same C): a delayed transmission whose departure
 * time the frame carries, with the receiver left on after it
 * (dwWaitForResponse), the next instant from uwb_sr_next_tx (adaptive
 * back-off, guard UWB_BCAST_GUARD_US as in the simulator), kept in the radio's
 * clock so the 1 ms task tick never shifts the period. Every range a frame
 * gives goes through the same scheme step as a TDMA range (uwb_range_step
 * with the estimate and covariance the frame carried, the anchor moved to the
 * range's instant by uwb_sr_anchor_now), at most cfg.rate_hz of
 * them per second (a bucket of UWB_SR_FUSE_BURST, as the simulator's bcast_fuse_hz; the
 * rest counted in cnt.unfused). The table, the rotation and every refusal are
 * the shared code's (uwb_sr_t.counts); refusals also count in the engine's
 * nForged / nReplay / nImplaus / nBadFrm. The frame counter is the engine's
 * (its persistent reservation), the key the engine's. Pairwise (a joint
 * update of two filters bound to one unicast exchange) is refused with it:
 * docs/ranging.md. Storage: a uwb_sr_t the caller provides. */
#ifndef UWB_PEER_TWR_H
#define UWB_PEER_TWR_H

#include <stdbool.h>
#include <stdint.h>

#include "libdw1000.h"
#include "stabilizer_types.h"
#include "uwb_auth.h"
#include "uwb_pairwise.h"
#include "uwb_peer_msg.h"
#include "uwb_pw_link.h"
#include "uwb_range_step.h"
#include "uwb_schedule.h"
#include "uwb_scheme.h"
#include "uwb_swarm_ranging.h"

#ifdef __cplusplus
extern "C" {
#endif

#define UWB_FINAL_DELAY_US 1500u   /* Answer rx -> Final tx: time to build and program the Final */
#define UWB_ANSWER_TIMEOUT_US 2500u /* Poll sent -> Answer must have arrived */
#define UWB_FINAL_TIMEOUT_US 3500u  /* Answer sent -> Final must have arrived */
/* dwStartTransmit -> RMARKER of an immediate frame: the preamble (128 symbols
 * of 1.017 us at PRF 64 MHz, MODE_SHORTDATA_FAST_ACCURACY) plus the SFD. */
#define UWB_TX_TO_RMARKER_US 130u
/* Phase errors below this are not corrected (no creep). The Poll carries how
 * late it left its slot start (1 ms task tick) and the receiver measures how
 * long ago it arrived with the radio clock, so the error left is the SPI and
 * clock jitter, tens of microseconds. */
#define UWB_SYNC_TOLERANCE_US 250u
/* Lead a delayed Final must still have when dwStartTransmit is issued: its
 * two SPI writes (TX_FCTRL, SYS_CTRL: 11 bytes with headers, ~6 us at
 * 21 MHz, ~70 us at the 1.3 MHz low speed) plus one deck-A transaction
 * holding the shared bus (196 bytes at 21 MHz: ~76 us), with margin. What is
 * left late after the check is caught by HPDWARN. */
#define UWB_FINAL_MIN_LEAD_US 200u
/* DW1000 SYS_STATUS bit 27 (HPDWARN, user manual 7.2.17): a delayed TX/RX
 * time more than half a clock period away, i.e. already past: the chip would
 * wait ~17 s for the clock to wrap. Write 1 to clear. */
#define UWB_DW_SYS_STATUS_HPDWARN (1ul << 27)
#define UWB_LOST_AFTER_MISSES 3u
#define UWB_DISABLED_POLL_US 100000u /* while disabled, re-read the config this often */
/* TX + RX antenna delay of the path (DW1000 ticks). Upstream's
 * LOCODECK_ANTENNA_DELAY (locodeck.h: 154.6 m x 499.2e6 x 128 / c = 32951
 * ticks, for channel 2); deck B runs channel 5, whose delay differs: calibrate
 * per deck pair (firmware/README.md, scripts/crazyflie/calibrate_antenna_delay.py). */
#define UWB_DEFAULT_ANTENNA_DELAY_TICKS 32951u
#define UWB_DEFAULT_SIGMA_TWR_M 0.16f
#define UWB_DEFAULT_RATE_HZ 10.0f
/* uwbB.scheme values: 0..3 are uwb_scheme_t (off, simple, CU, CI-CU); 4 is
 * the pairwise scheme, which is not a per-range R rule but a joint update;
 * 5 is split covariance intersection (uwb_range_step_ci: CU's range, then
 * the whole covariance inflated; TDMA and broadcast, needs the patched
 * estimator's enqueue_distance_scaled). */
#define UWB_TWR_SCHEME_PAIRWISE 4u
#define UWB_TWR_SCHEME_CI 5u
#define UWB_TWR_SCHEME_MAX UWB_TWR_SCHEME_CI
#define UWB_TWR_RX_BUF_BYTES 128u       /* longest frame accepted */
#define UWB_REPORT_TIMEOUT_US 3000u    /* Final sent -> Report must have arrived */
#define UWB_REPORT_TX_TIMEOUT_US 2000u /* Report programmed -> its sent interrupt */
/* cfg.protocol (uwbB.protocol) */
#define UWB_PROTOCOL_TDMA 0u
#define UWB_PROTOCOL_BROADCAST 1u
#define UWB_BCAST_DEFAULT_PERIOD_MS 50u /* the simulator's bcast_period_ms default */
/* The task wakes this long before its frame's programmed instant: one 1 ms
 * tick of wake-up jitter, reading the estimate, SipHash over the frame and
 * its 124 B over SPI (~60 us at 21 MHz), with UWB_FINAL_MIN_LEAD_US left.
 * From programming to departure the chip does not receive (0.3-1.3 ms of a
 * period, the cost of the tick). */
#define UWB_BCAST_TX_LEAD_US UWB_SR_TX_LEAD_US /* 1300 us (uwb_swarm_ranging.h: the simulator's guard has it too) */
/* uwb_sr_next_tx's guard: the simulator's two air times of a full frame
 * (124 B + FCS at 6.8 Mbps with 128 preamble symbols: 314 us) plus the
 * lead, during which our chip does not receive: a neighbour whose frame falls
 * there is not heard, and our frame falls in its lead when its instant
 * follows ours as closely (measured on the fakes with the simulator's guard
 * alone: pairs of 16 drones whose instants were 0.3-1.3 ms apart never
 * ranged). N drones need N x 1.93 ms of a period free of it: 31 ms of 50 at
 * N = 16; at N = 32 62 ms (uwb_sr_period_ms, the default swarm_config.py writes). */
#define UWB_BCAST_GUARD_US (UWB_BCAST_TX_LEAD_US + 628u)
/* A neighbour unheard for this many periods leaves the table (the simulator's 4). */
#define UWB_BCAST_AGE_PERIODS 4u


typedef struct {
  uint8_t enabled;      /* 0: radio idle, nothing sent or fused */
  uint8_t scheme;       /* uwb_scheme_t */
  uint8_t agent_id;     /* 0..n_agents-1, unique in the swarm */
  uint8_t n_agents;     /* 2..UWB_MAX_AGENTS, same on every agent */
  float rate_hz;        /* requested ranges/s per agent, clamped by the budget */
  float sigma_twr_m;    /* TWR noise the scheme assumes */
  uint32_t antenna_delay_ticks;
  uint8_t protocol;     /* UWB_PROTOCOL_TDMA (0, default) or UWB_PROTOCOL_BROADCAST */
  uint16_t period_ms;   /* broadcast: period of our frame, UWB_SR_MIN_PERIOD_MS..UWB_SR_MAX_PERIOD_MS (TDMA: unused) */
} uwb_peer_twr_config_t;

typedef enum {
  UWB_TWR_DISABLED = 0,
  UWB_TWR_LISTEN,
  UWB_TWR_WAIT_ANSWER, /* initiator: Poll out, Answer expected */
  UWB_TWR_SEND_FINAL,  /* initiator: delayed Final programmed */
  UWB_TWR_WAIT_FINAL,  /* responder: Answer out, Final expected */
  UWB_TWR_WAIT_REPORT, /* pairwise requester: Final out, Report expected */
  UWB_TWR_SEND_REPORT, /* pairwise responder: Report being sent */
  UWB_TWR_BCAST_TX     /* broadcast: our delayed frame programmed, not yet sent */
} uwb_twr_phase_t;

typedef struct {
  float range_m;  /* last DS-TWR range */
  float z_m;      /* last fused value (d for simple/CU, d_CI for CI-CU) */
  float r_m2;     /* last R given to the estimator */
  uint32_t ranges;  /* ranges measured from this peer */
  uint32_t fused;   /* of which handed to the estimator */
  uint8_t misses;   /* consecutive unanswered Polls */
} uwb_peer_stats_t;

typedef struct {
  uint32_t exchanges_ok;   /* ranges completed as responder */
  uint32_t polls_sent;
  uint32_t frames_sent;
  uint32_t timeouts;       /* exchanges abandoned (lost frame or silent peer) */
  uint32_t bad_frames;     /* frames that failed decoding (length, type, CRC, fields) */
  uint32_t rx_failed;      /* radio-level receive errors */
  uint32_t twr_errors;     /* inconsistent timestamps */
  uint32_t late_tx;        /* delayed Final too late: caught before dwStartTransmit or by HPDWARN after */
  uint32_t slots_busy;     /* own slot skipped: still in someone else's exchange */
  uint32_t scheme_skips;   /* ranges the scheme step did not fuse (except scheme off) */
  uint32_t sched_mismatch; /* Polls announcing another slot length or n_agents */
  uint32_t resyncs;        /* slot phase re-adopted from a heard Poll */
  uint32_t not_finite;     /* ranges whose measurement was not finite (never fused) */
  /* rejections by reason (issue 24) */
  uint32_t forged;         /* tag mismatch: wrong key, altered bytes, forged sender id, reply to another frame */
  uint32_t replayed;       /* counter already seen or older than the window */
  uint32_t implausible;    /* authentic but refused: decode fields, sender = dest, area, covariance, range */
  uint32_t old_version;    /* frames of wire version 1/2 (no authentication) */
  uint32_t unexpected;     /* frames for us no exchange awaits (not checkable, dropped) */
  uint32_t ctr_exhausted;  /* frames not sent: the counter reservation is used up */
  /* broadcast */
  uint32_t unfused;        /* ranges obtained but not fused: beyond rate_hz per second (uwb_sr_fuse) */
  uint32_t table_full;     /* frames of a new sender refused: neighbour table full (uwb_sr_t) */
  uint32_t other_protocol; /* frames of the other protocol (TDMA frames in broadcast, or the reverse): ignored */
} uwb_peer_twr_counters_t;

/* Authentication state of one engine (uwb_auth.h). */
typedef struct {
  uwb_auth_key_t key;
  uint8_t have_key;
  uwb_auth_tx_t tx;                    /* own counter and its reservation */
  uint32_t last_tx_ctr;                /* counter of our last frame: what a reply to it is bound to */
  uint32_t reply_ctr;                  /* counter of the peer frame we answer next */
  uwb_replay_t rx[UWB_MAX_AGENTS];     /* replay window per peer */
} uwb_peer_auth_t;



typedef struct {
  /* wiring */
  dwDevice_t *dev;
  const uwb_peer_twr_ops_t *ops;
  void *ops_ctx;
  /* configuration in force */
  uwb_peer_twr_config_t cfg;
  uwb_schedule_t sched;
  bool sched_valid;
  /* slot clock (MCU microseconds) */
  uint64_t now_us;
  uint64_t round_start_us;
  uint32_t round;
  uint64_t next_slot_us;
  uint64_t deadline_us; /* of the exchange in progress */
  /* exchange in progress */
  uwb_twr_phase_t phase;
  uint8_t peer;   /* target (initiator) or poller (responder) */
  uint8_t seq;
  uint64_t t_tx_poll, t_rx_answer, t_tx_final; /* initiator's DW ticks */
  uint64_t t_rx_poll, t_tx_answer;             /* responder's DW ticks */
  /* results */
  uwb_peer_stats_t peers[UWB_MAX_AGENTS];
  uint8_t rx_buf[UWB_TWR_RX_BUF_BYTES]; /* the frame being decoded */
  uwb_peer_twr_counters_t cnt;
  uwb_pw_link_t *pw; /* NULL: scheme 4 (pairwise) is refused as invalid */
  uwb_peer_auth_t auth;
  uwb_plausible_t plaus; /* what a peer may claim (uwb_peer_msg.h); defaults at init */
  /* broadcast (issue 23) */
  uwb_sr_t *sr;              /* NULL: broadcast refused as invalid */
  uint64_t bc_wake_us;       /* MCU time to program our next frame (its instant - UWB_BCAST_TX_LEAD_US) */
  uint64_t bc_next_ticks;    /* its instant in the radio's clock (40 bits) */
  uint32_t bc_rnd;           /* xorshift32 state: start phase and back-off draws */
} uwb_peer_twr_t;

/* Bind to a configured DW1000 (libdw1000 dwInit/dwConfigure done by the
 * driver) and start with cfg. Attaches its handlers and userdata to dev. */
void uwb_peer_twr_init(uwb_peer_twr_t *t, dwDevice_t *dev, const uwb_peer_twr_ops_t *ops, void *ops_ctx,
                       const uwb_peer_twr_config_t *cfg, uint64_t now_us);
/* The same with storage for the pairwise scheme (pw may be NULL). */
void uwb_peer_twr_init_pw(uwb_peer_twr_t *t, dwDevice_t *dev, const uwb_peer_twr_ops_t *ops, void *ops_ctx,
                          const uwb_peer_twr_config_t *cfg, uint64_t now_us, uwb_pw_link_t *pw);
/* The same with storage for the broadcast protocol too (sr may be NULL). */
void uwb_peer_twr_init_ex(uwb_peer_twr_t *t, dwDevice_t *dev, const uwb_peer_twr_ops_t *ops, void *ops_ctx,
                          const uwb_peer_twr_config_t *cfg, uint64_t now_us, uwb_pw_link_t *pw, uwb_sr_t *sr);

/* Apply a (possibly changed) configuration in flight: scheme changes take
 * effect on the next range, enable/rate/ids abort the exchange in progress
 * and restart listening. Invalid values leave ranging stopped (phase
 * DISABLED) until corrected. Returns true if the config is usable. */
bool uwb_peer_twr_set_config(uwb_peer_twr_t *t, const uwb_peer_twr_config_t *cfg, uint64_t now_us);

/* Abort any exchange and listen one round again (the driver calls it after
 * reconfiguring a chip that lost its configuration). Counters are kept. */
void uwb_peer_twr_restart(uwb_peer_twr_t *t, uint64_t now_us);

/* Service the DW1000 interrupt (calls dwHandleInterrupt, which calls back). */
void uwb_peer_twr_handle_interrupt(uwb_peer_twr_t *t, uint64_t now_us);

/* Run timers: own slot start, exchange timeouts. */
void uwb_peer_twr_on_timer(uwb_peer_twr_t *t, uint64_t now_us);

/* Absolute time (MCU us) at which uwb_peer_twr_on_timer must run next. */
uint64_t uwb_peer_twr_next_deadline_us(const uwb_peer_twr_t *t);

/* The swarm key and the own counter range [ctr_next, ctr_limit) (ctr_next
 * >= 1; the driver persists ctr_limit before the counters below it are used).
 * A new key clears the replay windows (a new session) and restarts ranging;
 * key NULL removes it (ranging stops). */
void uwb_peer_twr_set_auth(uwb_peer_twr_t *t, const uwb_auth_key_t *key, uint32_t ctr_next, uint32_t ctr_limit,
                           uint64_t now_us);
/* Raise the reservation (frames stop at ctr_limit until it is raised). */
void uwb_peer_twr_extend_ctr(uwb_peer_twr_t *t, uint32_t ctr_limit);
/* Bounds of what peers may claim (area, variances, range). */
void uwb_peer_twr_set_plausible(uwb_peer_twr_t *t, const uwb_plausible_t *p);

/* Peers believed lost (bit k = agent k). */
uint32_t uwb_peer_twr_lost_mask(const uwb_peer_twr_t *t);

#ifdef __cplusplus
}
#endif

#endif /* UWB_PEER_TWR_H */
