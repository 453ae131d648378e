/* The drone's side of the pairwise scheme (uwb_pairwise.h) between the
 * radio engine and upstream's estimator: the factors of one agent, their
 * clock and the corrections for the estimator's own updates, the prior read
 * from the estimator, and the hand-off of each own half into upstream's
 * queue. The radio engine (uwb_peer_twr.c) calls these at the exchange's
 * frames; the simulator's estimator=crazyflie (src/estimators/crazyflie/)
 * calls the same functions with the same hooks, so the code that flies is
 * the code simulated. No radio, no globals: all state in uwb_pw_link_t. */
#ifndef UWB_PW_LINK_H
#define UWB_PW_LINK_H

#include <stdbool.h>
#include <stdint.h>

#include "stabilizer_types.h"
#include "uwb_pairwise.h"
#include "uwb_peer_msg.h"
#include "uwb_range_step.h"
#include "uwb_scheme.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest swarm the pairwise scheme runs in: its factors cost ~292 B per peer
 * (2 x 36 floats, uwb_pairwise.h) in main RAM, and the scheme is tested up
 * to 8 agents. Build option (EXTRA_CFLAGS=-DUWB_PW_MAX_AGENTS=k, k <= 16);
 * nAgents above it with scheme 4 is refused as invalid. */
#ifndef UWB_PW_MAX_AGENTS
#define UWB_PW_MAX_AGENTS 8u
#endif

/* Upstream's filter as the patched estimatorKalmanGetSnapshot gives it:
 * S = [x, y, z, px, py, pz (body velocity), d0, d1, d2 (attitude error)],
 * R body to world, P (row-major). */
#define UWB_PW_KF_N 9
#define UWB_PW_GRAVITY_MPS2 9.81f /* upstream's GRAVITY_MAGNITUDE (physicalConstants.h) */
/* The scheme's CI window per third party (uwb_pairwise.h, UWB_PW_CI_WINDOW_S) with the whole
 * filter: 0, Luft's update unweighted. Chosen on the drone's filter in the simulator (limited
 * coverage, 10 Hz, n = 4 and 8, seeds 31-40, against 0.0125 and 0.025: docs/crazyflie_estimator.md,
 * "Pairwise on the drone's filter"); the position-only prior keeps UWB_PW_CI_WINDOW_S. */
#define UWB_PW_KF_CI_WINDOW_S 0.0
typedef struct {
  float S[UWB_PW_KF_N];
  float R[9];
  float P[UWB_PW_KF_N * UWB_PW_KF_N];
} uwb_pw_kalman_t;

/* The scheme's own state [p, v, b] read off upstream's 9 (firmware/README.md,
 * "Pairwise on the drone: the whole filter"): e = J e_9 with
 *   p = (x, y), v = R[0:2, :] (px, py, pz) (world velocity),
 *   b = g R22 R[0:2, 0:2] (-d1, d0) (the acceleration error a tilt error makes:
 *       upstream's F has px' = g R22 d1, py' = -g R22 d0, and the scheme's v' = -b).
 * x = J S (b = 0: no bias is estimated), P = J P_9 J^T. */
void uwb_pw_prior_from_kalman(const uwb_pw_kalman_t *k, uwb_real x[UWB_PW_N], uwb_real P[UWB_PW_NN]);
/* The own half u (uwb_pw_respond / uwb_pw_finish on that prior) as upstream's row:
 * h_9 = J^T u.h, so that upstream's update gives J K_9 = P h / (h^T P h + r): Luft's own half. */
void uwb_pw_kalman_row(const uwb_pw_kalman_t *k, const uwb_pw_scalar_t *u, uwb_real h9[UWB_PW_KF_N]);

/* The engine's hooks into the rest of the firmware (deck B: uwb_deck_b.c). */
typedef struct {
  /* Own 2-D estimate with covariance and height; false if there is none yet. */
  bool (*get_estimate)(void *ctx, uwb_pos_estimate_t *est, float *z_m);
  /* Hand one measurement to the estimator (estimatorEnqueueDistance on the Crazyflie). */
  void (*enqueue_distance)(void *ctx, const distanceMeasurement_t *m);
  /* Pairwise: hand one own half to the estimator; false if it was not queued
   * (upstream's queue full), and then the scheme does not commit it. `rel`
   * carries the virtual anchor relative to the estimate the half was computed
   * on (x, y, z = a - p_read; the estimator adds its own position when it
   * applies it: README, "Hand-off ... applied later"), `abs` the same
   * measurement with the absolute anchor for an estimator that cannot.
   * NULL: enqueue_distance(abs), taken as queued. */
  bool (*enqueue_pairwise)(void *ctx, const distanceMeasurement_t *rel, const distanceMeasurement_t *abs);
  /* Pairwise with the whole filter (firmware/patches: estimatorKalmanGetSnapshot): its state,
   * rotation and covariance of the latest iteration; false (or NULL): the position-only prior
   * and the distance hand-off above. */
  bool (*get_kalman)(void *ctx, uwb_pw_kalman_t *k);
  /* ... and the own half as one scalar update of the 9 states (MeasurementTypeStateScalar:
   * row h, innovation, stdDev, applied as an increment); false if not queued. */
  bool (*enqueue_state_scalar)(void *ctx, const float h[UWB_PW_KF_N], float error, float std_dev);
  /* Scheme ci (uwb_range_step_ci): the distance, then P <- cov_scale P in the same filter iteration
   * (firmware/patches: MeasurementTypeDistanceScaled). NULL (an unpatched tree): scheme ci is refused. */
  void (*enqueue_distance_scaled)(void *ctx, const distanceMeasurement_t *m, float cov_scale);
} uwb_peer_twr_ops_t;
#define UWB_PEER_TWR_OPS_HAS_ENQUEUE_PAIRWISE 1
#define UWB_PEER_TWR_OPS_HAS_KALMAN 1
#define UWB_PEER_TWR_OPS_HAS_DISTANCE_SCALED 1

/* Pairwise bookkeeping of the engine (the scheme's own counters are in
 * agent.count: committed_as_responder / _requester, refused, lost, ...). */
typedef struct {
  uint32_t applied;       /* own halves handed to the estimator (as responder + as requester) */
  uint32_t handoff_fail;  /* own halves committed by the scheme the hand-off could not express (never expected) */
  uint32_t reports_lost;  /* our requests whose Report did not come after the Final: pair unresolved */
  uint32_t silent;        /* Polls not answered: still unresolved toward the poller (uwb_pw_can_answer) */
  uint32_t naks;          /* Reports saying the peer refused */
  uint32_t resets;        /* pairs re-synchronised after a gen mismatch (a peer restarted) */
  uint32_t plain;         /* exchanges without the pairwise messages (no own estimate, or a peer on another scheme) */
  uint32_t contractions;  /* factor corrections for the estimator's own updates between exchanges (pw_untold) */
  uint32_t handoff_drops; /* own halves the estimator's queue refused: not committed (responder: NAK sent) */
} uwb_pw_link_counters_t;

/* All pairwise state of one agent: the factors toward up to
 * UWB_PW_MAX_AGENTS - 1 peers (uwb_pw_peer_t: 2 x 36 uwb_real each) and the
 * messages of the exchange in flight. The deck driver keeps one in static
 * memory. */
typedef struct {
  uwb_pw_agent_t agent;
  uwb_pw_peer_t peers[UWB_PW_MAX_AGENTS - 1u];
  uint8_t self_id, n_agents; /* the configuration the factors were made for */
  uint8_t pending;           /* requester: 0 none, 1 request out (no Final yet), 2 Final out */
  uint8_t have_req_a;        /* responder: req_a holds the Poll being answered */
  uint64_t clock_us;         /* MCU time up to which the factors were propagated (uwb_pw_predict_cvb) */
  uint8_t have_ref;          /* ref_cov holds the own position covariance the factors belong to */
  float ref_cov[3];          /* {Pxx, Pxy, Pyy} after the last operation the factors know of */
  uwb_pw_req_b_msg_t final_msg; /* requester: its REQ_B, timestamps filled at the Answer */
  uwb_pw_req_a_msg_t req_a;     /* responder: the requester's REQ_A */
  uwb_pw_req_a_msg_t scratch_req_a; /* a Poll-PW's REQ_A being encoded or decoded (static: off the deck task's stack) */
  uwb_pw_link_counters_t cnt;
  /* Working storage of one exchange step (static with the link, not on the
   * deck task's stack: firmware/README.md, "Stack budget"). */
  uwb_pw_staged_t staged;       /* the joint update held until our half is queued */
  uwb_pw_request_t rq;          /* responder: REQ_A + REQ_B; requester: the request being made */
  uwb_pw_report_t rep;          /* responder: the Report; requester: the one received */
  uwb_pw_report_msg_t rep_msg;
  uwb_pw_scalar_t half;         /* our half of the joint update */
  uwb_real x[UWB_PW_N], P[UWB_PW_NN]; /* the prior of our estimate (either role) */
  uwb_pw_kalman_t kf;                 /* the filter it was read from (get_kalman), when full = 1 */
  uint8_t full;                       /* 1: the prior is the whole filter's, the half a state scalar */
  uint64_t ref_us;                    /* full: the time of ref_cov, whose 6 x 6 is P (carried by F to the next read) */
  uint8_t tx[UWB_PW_REPORT_FRAME_BYTES]; /* the Report with its authentication trailer */
} uwb_pw_link_t;

/* How one own half went into the estimator (uwb_pw_link_respond / _report). */
typedef struct {
  uwb_step_result_t step; /* UWB_STEP_FUSED: handed to the estimator; SCHEME_OFF: nothing to apply */
  bool queued;            /* FUSED and the estimator's queue took it */
  uwb_range_meas_t meas;  /* FUSED: the measurement handed over (z, R) */
} uwb_pw_handoff_t;

/* New factors (all 0) toward every other agent of n_agents. */
void uwb_pw_link_init(uwb_pw_link_t *l, uint8_t self_id, uint8_t n_agents);
/* The factors carried to now_us (the scheme's own-state model over the elapsed time). */
void uwb_pw_link_clock(uwb_pw_link_t *l, uint64_t now_us);
/* Requester: an exchange with `target` begins (l->rq, l->scratch_req_a and
 * l->final_msg hold the request); false: none (no estimate, busy, unknown peer). */
bool uwb_pw_link_request(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, uint64_t now_us,
                         uint8_t target, uint8_t seq);
/* Requester: the exchange in flight ended without a Report (l->pending 2:
 * the Final went out, the peer may have applied its half). */
void uwb_pw_link_end_request(uwb_pw_link_t *l, uint64_t now_us);
/* Responder, at a Poll from `poller` carrying REQ_A: its gen settles ours;
 * false: stay silent (still unresolved toward the poller, or unknown; counted).
 * true: l->req_a kept for the Final. */
bool uwb_pw_link_poll(uwb_pw_link_t *l, uint64_t now_us, uint8_t poller, const uwb_pw_req_a_msg_t *req_a);
/* Requester, at the Answer: the responder's certain gen settles ours. */
void uwb_pw_link_answer(uwb_pw_link_t *l, uint64_t now_us, uint8_t sender, uint8_t gen, uint8_t flags);
/* Responder, l->rq complete (REQ_A + REQ_B) and the range measured: the joint
 * update, our half handed off (*ho), committed only if queued; l->rep is the
 * Report to send (a refusal if not committed). */
uwb_pw_status_t uwb_pw_link_respond(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, uint64_t now_us,
                                    float range_m, float sigma_twr_m, uint8_t requester, uwb_pw_handoff_t *ho);
/* Requester, l->rep the Report of the exchange in flight: our half handed off
 * (*ho) and committed if queued. UWB_PW_BAD_ARG: no own estimate (the pair
 * is left unresolved as if the Report were lost); UWB_PW_NAK: refused. */
uwb_pw_status_t uwb_pw_link_report(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, uint64_t now_us,
                                   float sigma_twr_m, uwb_pw_handoff_t *ho);

#ifdef __cplusplus
}
#endif

#endif /* UWB_PW_LINK_H */
