/* Pairwise cross-covariance tracking for inter-agent ranging (SPEC.md §5.2):
 * Luft, Schubert, Roumeliotis, Burgard 2018, "Recursive decentralized
 * localization for multi-robot systems with asynchronous pairwise
 * communication", IJRR. Shared by the simulator (double) and the Crazyflie
 * (float). Plain C11, no globals; all storage is the caller's.
 *
 * Each agent i keeps, per peer j, a factor sigma_ij (N x N) such that the
 * cross-covariance of their errors is  Sigma_ij = sigma_ij sigma_ji^T.
 * The host owns its filter (x, P, N states, positions at indices 0 and 1,
 * P row-major or column-major: it is symmetric) and tells this module about
 * every operation on it:
 *   prediction       x <- F x          : uwb_pw_predict_cvb / uwb_pw_apply_left  (sigma_ij <- F sigma_ij)
 *   private update   (TDOA, flow...)   : uwb_pw_private_update                    (sigma_ij <- (I - K H) sigma_ij)
 *   peer range       (two-way exchange): uwb_pw_begin / uwb_pw_respond / uwb_pw_finish / uwb_pw_abort
 *
 * Exchange (requester i, responder j), four frames on the radio:
 *   i --Poll  (REQ_A: x_i, P_i[:,pos], sigma_ij rows 0-1)--> j
 *   j --Answer---------------------------------------------> i   (j stays silent if uwb_pw_can_answer() is 0)
 *   i --Final (REQ_B: DS-TWR timestamps, sigma_ij rows 2-5)-> j   j measures the range, uwb_pw_respond():
 *                                                                  j updates itself, keeps Sigma_ij+ in full
 *   i <-Report (range, x_j, P_j pos block, sigma_ji rows 0-1)- j   uwb_pw_finish(): i updates itself, sigma_ij <- I
 * The cross-covariance after a range is the same whether one or both ends
 * applied it, so a lost Report leaves both consistent: the requester keeps two
 * candidate factors (peer committed / did not) until the next message from the
 * peer tells it the pair's commit count `gen`.
 *
 * Beyond two agents Luft's local correction of the factors toward the other
 * peers drops the correlation those peers share with the partner (the
 * swarm's common drift), so every further range re-counts it. This module
 * bounds that with a covariance-intersection weight over time (docs/ranging.md,
 * "Consistency beyond two agents"): each agent weights its ranges by
 * omega_i = min(1, dt_i / W_i), dt_i the time since its previous range and
 * W_i = window_s (n_peers - 1) (window_s per third party), so the weights of
 * its ranges within any W_i sum to at most one; the pair uses
 * omega = min(omega_i, omega_j) and divides the marginal terms of the
 * innovation variance by it. omega = 1 (Luft exactly) for an agent with one
 * peer, with window_s = 0, and when ranges are further apart than W_i. */
#ifndef UWB_PAIRWISE_H
#define UWB_PAIRWISE_H

#include <stddef.h>
#include <stdint.h>

#include "uwb_peer_msg.h"
#include "uwb_real.h"

#ifdef __cplusplus
extern "C" {
#endif

/* State the factors cover: the simulator's EKF [px, py, vx, vy, bx, by]. */
#define UWB_PW_N 6
#define UWB_PW_NN (UWB_PW_N * UWB_PW_N)

/* Default CI window per third party [s] (uwb_pw_agent_t.window_s): an agent
 * with n peers gives the ranges of any (n - 1) window_s one unit of weight.
 * Chosen on the 30-seed sweep and the 8-agent Monte-Carlo of
 * tests/firmware/test_uwb_pairwise.cpp (docs/ranging.md). */
#define UWB_PW_CI_WINDOW_S 0.025
/* Floor of the weight (two ranges in the same instant). */
#define UWB_PW_OMEGA_MIN (1.0 / 64.0)

typedef struct {
  uint8_t peer_id;
  uint8_t gen;        /* commits of this pair, mod 256 (same at both ends when in sync) */
  uint8_t unresolved; /* 1: our last request's Report was lost after the Final; alt = factor if the peer committed */
  uwb_real sigma[UWB_PW_NN]; /* sigma_i,peer, row-major, rows = own states */
  uwb_real alt[UWB_PW_NN];   /* candidate for gen + 1 while unresolved */
} uwb_pw_peer_t;

/* The requester's exchange in flight: its snapshot when it sent the request,
 * and T, its own error transition since then (e_now = T e_snapshot + ...). */
typedef struct {
  uint8_t active;
  uint16_t peer;   /* index into peers */
  uint8_t seq, gen;
  uwb_real x0[UWB_PW_N];
  uwb_real P0[UWB_PW_NN];
  uwb_real sigma0[UWB_PW_NN];
  uwb_real T[UWB_PW_NN];
} uwb_pw_pending_t;

typedef struct {
  uint32_t committed_as_responder;
  uint32_t committed_as_requester;
  uint32_t refused;        /* requests we refused (busy/unresolved, gen mismatch, degenerate geometry) */
  uint32_t nak_received;   /* our requests the peer refused */
  uint32_t lost;           /* our requests aborted (uwb_pw_abort) */
  uint32_t resolved_committed, resolved_not; /* how unresolved exchanges turned out */
  uint32_t desync;         /* gen mismatches no rule explains (should stay 0) */
} uwb_pw_counters_t;

typedef struct {
  uint8_t self_id;
  /* 1: the range's second-order term in the innovation and its variance (joint_terms in
   * uwb_pairwise.c); 0 after init, set by the host whose prior may be metres wide against the
   * range (deck B with the whole Kalman filter, uwb_pw_link.c) */
  uint8_t second_order;
  uint16_t n_peers;
  uwb_pw_peer_t *peers;
  uwb_pw_pending_t pending;
  uwb_pw_counters_t count;
  uwb_real pending_dt_s; /* predictions not yet applied to the factors (uwb_pw_predict_cvb) */
  uwb_real window_s;     /* CI window per third party (UWB_PW_CI_WINDOW_S after init; 0: plain Luft); the host may change it */
  uwb_real since_s;      /* time since this agent last applied a range (summed uwb_pw_predict_cvb dt) */
} uwb_pw_agent_t;

/* What the requester sends (REQ_A + REQ_B), in the scheme's scalar type. */
typedef struct {
  uint8_t sender_id, dest_id, seq, gen, flags; /* flags: UWB_PW_FLAG_UNRESOLVED */
  uwb_real x_m, y_m;
  uwb_real pcol[UWB_PW_N][2];  /* P[:, (px, py)] */
  uwb_real sigma[UWB_PW_NN];   /* factor toward dest, row-major */
  uwb_real omega;              /* the requester's CI weight at uwb_pw_begin, 0 < omega <= 1 */
} uwb_pw_request_t;

/* What the responder returns. Values are the responder's before its update. */
typedef struct {
  uint8_t sender_id, dest_id, seq, gen, flags; /* flags: UWB_PW_FLAG_COMMITTED; gen: responder's count before */
  uwb_real range_m;
  uwb_real x_m, y_m, pxx_m2, pxy_m2, pyy_m2;
  uwb_real sigma_pos[2][UWB_PW_N]; /* rows px, py of the responder's factor toward the requester */
  uwb_real omega;                  /* the CI weight the responder applied (min of both ends'), 0 < omega <= 1 */
} uwb_pw_report_t;

/* Own half of a range as one scalar measurement of the host's own state:
 * innovation, row H (N entries) and variance R. The host applies it with its
 * standard scalar update (ungated: the pair's bookkeeping assumes it is
 * applied), which gives exactly the joint filter's K = Cov(e, nu) / S. On the
 * Crazyflie this is what upstream's kalmanCoreScalarUpdate takes. */
typedef struct {
  uwb_real innovation;
  uwb_real h[UWB_PW_N];
  uwb_real r;
} uwb_pw_scalar_t;

typedef enum {
  UWB_PW_OK = 0,
  UWB_PW_REFUSED = 1,         /* responder: not applied (see counters), NAK report filled */
  UWB_PW_NAK = 2,             /* requester: the peer refused; pending resolved and dropped */
  UWB_PW_SKIP_COINCIDENT = 3, /* estimates closer than UWB_SCHEME_COINCIDENT_EPS_M */
  UWB_PW_SKIP_NONFINITE = 4,  /* NaN/Inf input or result, or innovation variance <= 0 */
  UWB_PW_BUSY = 5,            /* requester: an exchange is already in flight */
  UWB_PW_STALE = 6,           /* requester: report for no / another exchange; ignored */
  UWB_PW_BAD_ARG = 7
} uwb_pw_status_t;

/* peers: caller storage for n_peers entries, peer_ids their ids. Factors start
 * at 0 (independent initial estimates), gen 0; window_s = UWB_PW_CI_WINDOW_S,
 * since_s a full window (the first range has weight 1). */
void uwb_pw_agent_init(uwb_pw_agent_t *a, uint8_t self_id, uwb_pw_peer_t *peers, uint16_t n_peers,
                       const uint8_t *peer_ids);

/* Index of peer `id`, or -1. */
int uwb_pw_find_peer(const uwb_pw_agent_t *a, uint8_t id);

/* Prediction of the [p, v, b] model (the simulator's EKF) over dt:
 * F = [[I, dt I, -dt^2/2 I], [0, I, -dt I], [0, 0, I]] applied from the left
 * to every factor (and to the pending T). Also the clock of the CI weight:
 * hosts whose predictions do not go through here (uwb_pw_apply_left only)
 * advance since_s themselves. */
void uwb_pw_predict_cvb(uwb_pw_agent_t *a, uwb_real dt_s);

/* Applies the summed predictions now (every other call does it first); for
 * reading the factors directly (uwb_pw_cross_cov, diagnostics). */
void uwb_pw_flush(uwb_pw_agent_t *a);

/* Any other linear operation on the own error, e_i <- A e_i (A row-major N x N). */
void uwb_pw_apply_left(uwb_pw_agent_t *a, const uwb_real *A);

/* After a private scalar update with gain k = P H^T / S and row h = H:
 * every factor <- (I - k h^T) factor. */
void uwb_pw_private_update(uwb_pw_agent_t *a, const uwb_real *k, const uwb_real *h);

/* For a host whose prior carries the own velocity and bias (the drone's whole
 * filter, uwb_pw_link.c) but whose own updates between exchanges are not told
 * row by row: the own velocity and bias errors are taken to correlate with
 * every peer only through the own position error, as the host's prior says
 * they regress on it: rows 2..5 of every own matrix <- G rows 0..1, with
 * G = P[vb, p] P[p, p]^{-1}. Call it with the prior of the exchange, after the
 * factors were carried to now. 0 ok, -1 if P[p, p] is not positive definite
 * (nothing changed). */
int uwb_pw_condition_on_position(uwb_pw_agent_t *a, const uwb_real *P);

/* Gain of a scalar update on the host's prior P: k = P h / (h^T P h + r). 0 ok, -1 if S <= 0 or not finite. */
int uwb_pw_gain(const uwb_real *P, const uwb_real *h, uwb_real r, uwb_real *k);

/* Any v2 frame from `peer_id` (its header's gen and flags) settles an
 * unresolved pair, unless the sender is itself unresolved (flag set). Call it
 * on every Poll and Answer-time header before deciding what to send. */
void uwb_pw_observe(uwb_pw_agent_t *a, uint8_t peer_id, uint8_t gen, uint8_t flags);

/* 0 while this agent must not answer `peer_id`'s Poll: it is still unresolved
 * toward it (the Poll came from an unresolved sender too, so nothing could
 * settle it) and could not commit. Staying silent keeps the requester from
 * sending its Final, so the two ends are never unresolved at the same time. */
int uwb_pw_can_answer(const uwb_pw_agent_t *a, uint8_t peer_id);

/* Requester: snapshot the own filter (x, P) and fill the request to peer index
 * `peer`. BUSY if an exchange is in flight. */
uwb_pw_status_t uwb_pw_begin(uwb_pw_agent_t *a, uint16_t peer, uint8_t seq, const uwb_real *x, const uwb_real *P,
                             uwb_pw_request_t *out);

/* Responder: the range (measured to the requester) as one joint EKF update
 * over both agents' states (Luft 2018 relative update) on our filter (x, P):
 * on OK, *upd is our half, which the host must apply now (uwb_pw_apply_scalar
 * or its own scalar update); the new cross-covariance is kept in full, the
 * factors toward the other peers are corrected, and the report says so.
 * REFUSED (nothing changed, report = NAK carrying our gen) when the request's
 * gen does not match, we are unresolved toward the requester, or the geometry
 * is degenerate; `out` is always filled when `a`, `out` and `req` are non-NULL. */
uwb_pw_status_t uwb_pw_respond(uwb_pw_agent_t *a, const uwb_pw_request_t *req, uwb_real range_m,
                               uwb_real sigma_twr_m, const uwb_real *x, const uwb_real *P, uwb_pw_report_t *out,
                               uwb_pw_scalar_t *upd);

/* Requester: the report of the exchange in flight. COMMITTED and OK: *upd is
 * our half of the same joint update (computed on the snapshot, carried to now
 * by T) for the host to apply to its current filter (prior P given here);
 * sigma_i,peer <- T. NAK: resolve an unresolved pair from the report's gen.
 * Either way the exchange ends (also when our half cannot be formed: the
 * peer's half stands, and so does the factor). */
uwb_pw_status_t uwb_pw_finish(uwb_pw_agent_t *a, const uwb_pw_report_t *rep, uwb_real sigma_twr_m, const uwb_real *P,
                              uwb_pw_scalar_t *upd);

/* The same two calls with the commit held back until the host knows its half
 * reached its filter (on the Crazyflie upstream's estimator queue may be full):
 * on OK, *st holds everything uwb_pw_respond / uwb_pw_finish would change
 * beyond what is certain without our half, and nothing of it is applied yet.
 * uwb_pw_commit(a, st, out) then applies it (out: the responder's report,
 * made a commit; NULL for the requester). Not committing means:
 *   responder: nothing changed, `out` stays a refusal (NAK carrying our gen),
 *              so the requester does not apply its half either;
 *   requester: the peer applied its half and we did not: our factor toward it
 *              and the pair's gen are those of a committed peer (already set,
 *              as uwb_pw_finish does when our half cannot be formed), and the
 *              other factors are left as they were (our error did not change).
 * uwb_pw_respond and uwb_pw_finish are these calls with the commit made at
 * once, operation for operation. The staged data is the caller's storage. */
typedef struct {
  uint8_t valid;
  uint8_t responder;  /* 1: from uwb_pw_respond_staged, 0: from uwb_pw_finish_staged */
  uint16_t peer;      /* index into peers */
  uwb_real c[UWB_PW_N], w[UWB_PW_N], s; /* the own rank-1 correction (I - c w^T / s) of the other factors */
  uwb_real omega;
  uwb_real cross[UWB_PW_NN];            /* responder: Sigma_ab+, its new factor toward the requester */
} uwb_pw_staged_t;
uwb_pw_status_t uwb_pw_respond_staged(uwb_pw_agent_t *a, const uwb_pw_request_t *req, uwb_real range_m,
                                      uwb_real sigma_twr_m, const uwb_real *x, const uwb_real *P,
                                      uwb_pw_report_t *out, uwb_pw_scalar_t *upd, uwb_pw_staged_t *st);
uwb_pw_status_t uwb_pw_finish_staged(uwb_pw_agent_t *a, const uwb_pw_report_t *rep, uwb_real sigma_twr_m,
                                     const uwb_real *P, uwb_pw_scalar_t *upd, uwb_pw_staged_t *st);
void uwb_pw_commit(uwb_pw_agent_t *a, uwb_pw_staged_t *st, uwb_pw_report_t *out);
/* Standard scalar update of (x, P) with *u (Joseph form with the optimal gain),
 * for hosts without their own. 0 ok, -1 degenerate. */
int uwb_pw_apply_scalar(const uwb_pw_scalar_t *u, uwb_real *x, uwb_real *P);

/* Requester: the exchange in flight ended without a report. final_sent = 0:
 * the peer cannot have committed (no Final went out): nothing changes.
 * final_sent = 1: it may have: the pair becomes unresolved. */
void uwb_pw_abort(uwb_pw_agent_t *a, int final_sent);

/* The pair's cross-covariance block Sigma_ij = sigma_ij sigma_ji^T (row-major
 * N x N, rows = i's states), for tests and diagnostics. */
void uwb_pw_cross_cov(const uwb_real *sigma_ij, const uwb_real *sigma_ji, uwb_real *out);

/* Logical request/report <-> wire frames (float32; uwb_peer_msg.h).
 * from_wire checks that REQ_A and REQ_B belong together (same sender, dest,
 * seq; gen and flags travel in REQ_A only): 0 ok, UWB_PEER_MSG_ERR_FIELD
 * otherwise. */
void uwb_pw_request_to_wire(const uwb_pw_request_t *r, uwb_pw_req_a_msg_t *a, uwb_pw_req_b_msg_t *b);
int uwb_pw_request_from_wire(const uwb_pw_req_a_msg_t *a, const uwb_pw_req_b_msg_t *b, uwb_pw_request_t *out);
void uwb_pw_report_to_wire(const uwb_pw_report_t *r, uwb_pw_report_msg_t *m);
void uwb_pw_report_from_wire(const uwb_pw_report_msg_t *m, uwb_pw_report_t *out);

const char *uwb_pw_status_name(uwb_pw_status_t st);

#ifdef __cplusplus
}
#endif

#endif /* UWB_PAIRWISE_H */
