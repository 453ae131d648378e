/* The drone's side of the pairwise scheme: uwb_pw_link.h. Moved out of the
 * radio engine (uwb_peer_twr.c) unchanged, so that the simulator runs it. */
#include "uwb_pw_link.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

/* Factors toward every other agent, all 0 (Luft initialisation: independent
 * estimates), for the configured ids. */
void uwb_pw_link_init(uwb_pw_link_t *l, uint8_t self_id, uint8_t n_agents) {
  uint8_t ids[UWB_PW_MAX_AGENTS - 1u];
  uint16_t n = 0;
  for (uint8_t j = 0; j < n_agents && n < UWB_PW_MAX_AGENTS - 1u; j++)
    if (j != self_id) ids[n++] = j;
  uwb_pw_agent_init(&l->agent, self_id, l->peers, n, ids);
  l->self_id = self_id;
  l->n_agents = n_agents;
  l->pending = 0;
  l->have_req_a = 0;
  l->have_ref = 0;
}

/* The own state's transition since the last pairwise event, applied to the
 * factors before they are used: upstream's Kalman does not expose its F, so
 * this is the scheme's constant-velocity model over the elapsed MCU time
 * (uwb_pw_predict_cvb; also the clock of the scheme's weights). With the
 * position-only prior (uwb_pw_prior_from_estimate) the factors' velocity
 * rows are 0 and F leaves the cross-covariance unchanged: between exchanges
 * it is held, which is exact for a random walk (README, "Pairwise on the drone"). */
void uwb_pw_link_clock(uwb_pw_link_t *l, uint64_t now_us) {
  if (now_us > l->clock_us) {
    uwb_pw_predict_cvb(&l->agent, (uwb_real)((float)(now_us - l->clock_us) * 1e-6f));
  }
  l->clock_us = now_us;
}

/* Symmetric square root of the SPD 2x2 {a, b, c} = [[a, b], [b, c]]:
 * sqrt(X) = (X + sqrt(det X) I) / sqrt(tr X + 2 sqrt(det X)). 0 if not SPD. */
static int sqrt2(const float x[3], float out[3]) {
  const float det = x[0] * x[2] - x[1] * x[1];
  if (!(x[0] > 0.0f) || !(det > 0.0f)) return 0;
  const float sd = sqrtf(det), t = sqrtf(x[0] + x[2] + 2.0f * sd);
  if (!(t > 0.0f)) return 0;
  out[0] = (x[0] + sd) / t;
  out[1] = x[1] / t;
  out[2] = (x[2] + sd) / t;
  return 1;
}

/* The estimator's own updates between two pairwise events (deck A's TDoA,
 * flow; upstream exposes neither their K nor their H) as one transition of
 * the own position error, e_now = A e_ref, applied to every factor
 * (Sigma_ij <- A Sigma_ij: Luft's private update is (I - K H) sigma_ij).
 * Only the covariances are seen, P_ref then and P_now now:
 *   A = P_ref^{1/2} clip(M) P_ref^{-1/2},  M = P_ref^{-1/2} P_now P_ref^{-1/2},
 * clip: the eigenvalues of M capped at 1. For updates alone P_now = A P_ref
 * (each (I - K H) P is symmetric) and M <= I: A is exact; for predictions
 * alone (process noise; the factors' F is applied by pw_clock) M >= I and
 * A = I, also exact; in between it is an approximation (README). */
static void pw_untold(uwb_pw_link_t *l, const uwb_pos_estimate_t *now) {
  const float p_now[3] = {(float)now->pxx_m2, (float)now->pxy_m2, (float)now->pyy_m2};
  if (!l->have_ref || (p_now[0] == l->ref_cov[0] && p_now[1] == l->ref_cov[1] && p_now[2] == l->ref_cov[2])) {
    memcpy(l->ref_cov, p_now, sizeof l->ref_cov);
    l->ref_us = l->clock_us;
    l->have_ref = 1;
    return;
  }
  float r_half[3];
  if (!sqrt2(l->ref_cov, r_half)) {
    memcpy(l->ref_cov, p_now, sizeof l->ref_cov);
    l->ref_us = l->clock_us;
    return;
  }
  const float rd = r_half[0] * r_half[2] - r_half[1] * r_half[1];
  const float ri[3] = {r_half[2] / rd, -r_half[1] / rd, r_half[0] / rd}; /* P_ref^{-1/2} */
  /* M = Ri P Ri (symmetric) */
  const float q0 = ri[0] * p_now[0] + ri[1] * p_now[1], q1 = ri[0] * p_now[1] + ri[1] * p_now[2];
  const float q2 = ri[1] * p_now[0] + ri[2] * p_now[1], q3 = ri[1] * p_now[1] + ri[2] * p_now[2];
  const float m0 = q0 * ri[0] + q1 * ri[1], m1 = q0 * ri[1] + q1 * ri[2], m2 = q2 * ri[1] + q3 * ri[2];
  /* eigen-decomposition of [[m0, m1], [m1, m2]], eigenvalues capped at 1 */
  const float half_tr = 0.5f * (m0 + m2), dlt = 0.5f * (m0 - m2);
  const float rad = sqrtf(dlt * dlt + m1 * m1);
  const float l1 = half_tr + rad, l2 = half_tr - rad;
  float c0, c1, c2; /* clip(M) */
  if (l1 <= 1.0f) {
    c0 = m0, c1 = m1, c2 = m2;
  } else if (l2 >= 1.0f || !(rad > 0.0f)) {
    c0 = 1.0f, c1 = 0.0f, c2 = 1.0f;
  } else {
    /* unit eigenvector of l1: (m1, l1 - m0) or (l1 - m2, m1), the better conditioned */
    float vx = m1, vy = l1 - m0;
    if (fabsf(l1 - m2) > fabsf(vy)) {
      vx = l1 - m2;
      vy = m1;
    }
    const float vn = sqrtf(vx * vx + vy * vy);
    vx /= vn;
    vy /= vn;
    /* clip(M) = 1 v v^T + l2 (I - v v^T) */
    c0 = l2 + (1.0f - l2) * vx * vx;
    c1 = (1.0f - l2) * vx * vy;
    c2 = l2 + (1.0f - l2) * vy * vy;
  }
  /* A = Rh clip(M) Ri (2x2, not symmetric) */
  const float e0 = r_half[0] * c0 + r_half[1] * c1, e1 = r_half[0] * c1 + r_half[1] * c2;
  const float e2 = r_half[1] * c0 + r_half[2] * c1, e3 = r_half[1] * c1 + r_half[2] * c2;
  const float a00 = e0 * ri[0] + e1 * ri[1], a01 = e0 * ri[1] + e1 * ri[2];
  const float a10 = e2 * ri[0] + e3 * ri[1], a11 = e2 * ri[1] + e3 * ri[2];
  memcpy(l->ref_cov, p_now, sizeof l->ref_cov);
  l->ref_us = l->clock_us;
  if (!isfinite(a00) || !isfinite(a01) || !isfinite(a10) || !isfinite(a11)) return;
  if (a00 == 1.0f && a01 == 0.0f && a10 == 0.0f && a11 == 1.0f) return;
  uwb_real A[UWB_PW_NN];
  memset(A, 0, sizeof A);
  for (int k = 0; k < UWB_PW_N; k++) A[k * UWB_PW_N + k] = (uwb_real)1;
  A[0] = a00;
  A[1] = a01;
  A[UWB_PW_N] = a10;
  A[UWB_PW_N + 1] = a11;
  uwb_pw_apply_left(&l->agent, A);
  l->cnt.contractions++;
}

/* After an own half was handed off: the position covariance the estimator
 * will hold once it applied it, P_pos - c c^T / S (c = P h, S = h^T P h + r
 * on the prior the half was computed on): the reference of the next pw_untold. */
static void pw_after_update(uwb_pw_link_t *l, const uwb_pw_scalar_t *u) {
  uwb_real c[2] = {0, 0}, s = u->r;
  for (int i = 0; i < UWB_PW_N; i++) {
    uwb_real ci = 0;
    for (int k = 0; k < UWB_PW_N; k++) ci += l->P[i * UWB_PW_N + k] * u->h[k];
    s += u->h[i] * ci;
    if (i < 2) c[i] = ci;
  }
  if (!(s > 0) || !isfinite(s)) return;
  l->ref_cov[0] = (float)(l->P[0] - c[0] * c[0] / s);
  l->ref_cov[1] = (float)(l->P[1] - c[0] * c[1] / s);
  l->ref_cov[2] = (float)(l->P[UWB_PW_N + 1] - c[1] * c[1] / s);
  l->have_ref = 1;
  if (l->full) { /* the whole posterior P - c c^T / S: the reference the next read carries to its time */
    uwb_real cf[UWB_PW_N];
    for (int i = 0; i < UWB_PW_N; i++) {
      cf[i] = 0;
      for (int k = 0; k < UWB_PW_N; k++) cf[i] += l->P[i * UWB_PW_N + k] * u->h[k];
    }
    for (int i = 0; i < UWB_PW_NN; i++) l->P[i] -= cf[i / UWB_PW_N] * cf[i % UWB_PW_N] / s;
    l->ref_us = l->clock_us;
  }
}

/* full: the reference carried to now by the scheme's F (uwb_pw_predict_cvb's model), so that what
 * pw_untold attributes to the estimator's own updates is measured against the predicted covariance
 * (the factors are carried by the same F in uwb_pw_link_clock). Before the read overwrites l->P. */
static void ref_predict(uwb_pw_link_t *l, uint64_t now_us) {
  if (!l->full || !l->have_ref || now_us <= l->ref_us) return;
  const uwb_real dt = (uwb_real)((float)(now_us - l->ref_us) * 1e-6f), c = -(uwb_real)0.5 * dt * dt;
  const uwb_real f[3] = {1, dt, c}; /* rows p of F: p + dt v - dt^2/2 b */
  uwb_real q[3] = {0, 0, 0};        /* {xx, xy, yy} of F P F^T */
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) {
      const uwb_real w = f[a] * f[b];
      q[0] += w * l->P[(2 * a) * UWB_PW_N + 2 * b];
      q[1] += w * l->P[(2 * a) * UWB_PW_N + 2 * b + 1];
      q[2] += w * l->P[(2 * a + 1) * UWB_PW_N + 2 * b + 1];
    }
  l->ref_cov[0] = (float)q[0];
  l->ref_cov[1] = (float)q[1];
  l->ref_cov[2] = (float)q[2];
  l->ref_us = now_us;
}

/* Row i of J (uwb_pw_link.h): up to 3 (state, coefficient) pairs. */
static int j_row(const uwb_pw_kalman_t *k, int i, int idx[3], uwb_real cf[3]) {
  const float *R = k->R;
  const uwb_real g22 = (uwb_real)UWB_PW_GRAVITY_MPS2 * (uwb_real)R[8];
  switch (i) {
    case 0: case 1:
      idx[0] = i;
      cf[0] = 1;
      return 1;
    case 2: case 3:
      for (int c = 0; c < 3; c++) {
        idx[c] = 3 + c;
        cf[c] = (uwb_real)R[3 * (i - 2) + c];
      }
      return 3;
    default: /* b = g R22 R[r, 0:2] (-d1, d0) */
      idx[0] = 6;
      cf[0] = g22 * (uwb_real)R[3 * (i - 4) + 1];
      idx[1] = 7;
      cf[1] = -g22 * (uwb_real)R[3 * (i - 4) + 0];
      return 2;
  }
}

void uwb_pw_prior_from_kalman(const uwb_pw_kalman_t *k, uwb_real x[UWB_PW_N], uwb_real P[UWB_PW_NN]) {
  int ia[3], ib[3];
  uwb_real ca[3], cb[3];
  for (int i = 0; i < UWB_PW_N; i++) {
    const int na = j_row(k, i, ia, ca);
    x[i] = 0;
    if (i < 4)
      for (int a = 0; a < na; a++) x[i] += ca[a] * (uwb_real)k->S[ia[a]];
    for (int j = 0; j <= i; j++) {
      const int nb = j_row(k, j, ib, cb);
      uwb_real v = 0;
      for (int a = 0; a < na; a++)
        for (int b = 0; b < nb; b++) v += ca[a] * cb[b] * (uwb_real)k->P[ia[a] * UWB_PW_KF_N + ib[b]];
      P[i * UWB_PW_N + j] = v;
      P[j * UWB_PW_N + i] = v;
    }
  }
}

void uwb_pw_kalman_row(const uwb_pw_kalman_t *k, const uwb_pw_scalar_t *u, uwb_real h9[UWB_PW_KF_N]) {
  int idx[3];
  uwb_real cf[3];
  for (int a = 0; a < UWB_PW_KF_N; a++) h9[a] = 0;
  for (int i = 0; i < UWB_PW_N; i++) {
    const int n = j_row(k, i, idx, cf);
    for (int a = 0; a < n; a++) h9[idx[a]] += u->h[i] * cf[a];
  }
}

static bool read_estimate(const uwb_peer_twr_ops_t *ops, void *ctx, uwb_pos_estimate_t *self, float *z_m) {
  *z_m = 0.0f;
  return ops != NULL && ops->get_estimate != NULL && ops->get_estimate(ctx, self, z_m);
}

static bool finite_all(const float *v, int n) {
  for (int i = 0; i < n; i++)
    if (!isfinite(v[i])) return false;
  return true;
}

/* The own estimate and the prior the scheme works on (l->x, l->P): the whole
 * filter when the estimator gives it and takes state scalars (l->full), else
 * deck B's position estimate with the position-only prior. */
static bool read_prior(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, uwb_pos_estimate_t *self,
                       float *z_m) {
  l->full = 0;
  if (ops != NULL && ops->get_kalman != NULL && ops->enqueue_state_scalar != NULL && ops->get_kalman(ctx, &l->kf) &&
      finite_all(l->kf.S, UWB_PW_KF_N) && finite_all(l->kf.R, 9) && finite_all(l->kf.P, UWB_PW_KF_N * UWB_PW_KF_N)) {
    const float *P = l->kf.P;
    self->x_m = l->kf.S[0];
    self->y_m = l->kf.S[1];
    self->pxx_m2 = P[0];
    self->pxy_m2 = P[1];
    self->pyy_m2 = P[UWB_PW_KF_N + 1];
    *z_m = l->kf.S[2];
    uwb_pw_prior_from_kalman(&l->kf, l->x, l->P);
    l->full = 1;
    l->agent.window_s = (uwb_real)UWB_PW_KF_CI_WINDOW_S;
    /* Upstream's filter sizes its tilt noise for a real gyro (0.1 rad/s): out of the anchors'
     * coverage its position covariance grows to metres within seconds, as wide as the range to a
     * peer, where the range's first-order update fails (uwb_pairwise.c, joint_terms). */
    l->agent.second_order = 1;
    return true;
  }
  l->agent.window_s = (uwb_real)UWB_PW_CI_WINDOW_S;
  l->agent.second_order = 0;
  if (!read_estimate(ops, ctx, self, z_m)) return false;
  uwb_pw_prior_from_estimate(self, l->x, l->P);
  return true;
}

/* The own half as one state scalar of upstream's filter (l->full). */
static uwb_step_result_t state_scalar(const uwb_pw_link_t *l, float h[UWB_PW_KF_N], float *error, float *std_dev) {
  uwb_real h9[UWB_PW_KF_N];
  uwb_pw_kalman_row(&l->kf, &l->half, h9);
  for (int a = 0; a < UWB_PW_KF_N; a++) h[a] = (float)h9[a];
  *error = (float)l->half.innovation;
  *std_dev = sqrtf((float)l->half.r);
  if (!finite_all(h, UWB_PW_KF_N) || !isfinite(*error) || !isfinite(*std_dev) || !(*std_dev > 0.0f) ||
      !isfinite(*std_dev * *std_dev))
    return UWB_STEP_NOT_FINITE;
  return UWB_STEP_FUSED;
}

void uwb_pw_link_end_request(uwb_pw_link_t *l, uint64_t now_us) {
  if (l == NULL || l->pending == 0u) return;
  const int final_sent = l->pending == 2u;
  uwb_pw_link_clock(l, now_us);
  uwb_pw_abort(&l->agent, final_sent);
  if (final_sent) l->cnt.reports_lost++;
  l->pending = 0;
}

/* The hand-off's queue took the half (applied, the half's bookkeeping
 * advanced) or was full (counted, nothing may be committed). */
static bool queued_or_dropped(uwb_pw_link_t *l, uwb_pw_handoff_t *ho, bool queued) {
  if (!queued) {
    l->cnt.handoff_drops++;
    return false;
  }
  ho->queued = true;
  l->cnt.applied++;
  pw_after_update(l, &l->half);
  return true;
}

/* One own half into upstream's estimator through the distance hand-off.
 * true: queued (or nothing to apply), the caller commits the staged update;
 * false: not queued, nothing may be committed (counted). */
static bool hand_off(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, const uwb_pos_estimate_t *self,
                     float z_m, uint8_t peer, uwb_pw_handoff_t *ho) {
  distanceMeasurement_t dist;
  ho->queued = false;
  if (l->full) { /* the whole filter: an increment with the row over its 9 states */
    float h[UWB_PW_KF_N], error, std_dev;
    ho->step = state_scalar(l, h, &error, &std_dev);
    if (ho->step != UWB_STEP_FUSED) {
      l->cnt.handoff_fail++;
      return false;
    }
    ho->meas.z_m = (uwb_real)error;
    ho->meas.r_m2 = (uwb_real)(std_dev * std_dev);
    /* the call on its own line: the stack check reads the pointer called at the call's location */
    const bool queued = ops->enqueue_state_scalar(ctx, h, error, std_dev);
    return queued_or_dropped(l, ho, queued);
  }
  ho->step = uwb_range_step_pairwise(&l->half, self, z_m, peer, &dist, &ho->meas);
  if (ho->step == UWB_STEP_SCHEME_OFF) { /* no own correction: applied by doing nothing */
    l->cnt.applied++;
    return true;
  }
  if (ho->step != UWB_STEP_FUSED) { /* the hand-off cannot express it: not committed */
    l->cnt.handoff_fail++;
    return false;
  }
  /* The anchor relative to the estimate the half was computed on: applied at
   * the estimator's position then, the correction is the one computed now. */
  distanceMeasurement_t rel = dist;
  rel.x = dist.x - (float)self->x_m;
  rel.y = dist.y - (float)self->y_m;
  rel.z = 0.0f; /* the anchor's z is the own height (the message is 2-D) */
  bool queued = true;
  if (ops != NULL && ops->enqueue_pairwise != NULL) {
    queued = ops->enqueue_pairwise(ctx, &rel, &dist);
  } else if (ops != NULL && ops->enqueue_distance != NULL) {
    ops->enqueue_distance(ctx, &dist);
  }
  return queued_or_dropped(l, ho, queued);
}

bool uwb_pw_link_request(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, uint64_t now_us,
                         uint8_t target, uint8_t seq) {
  uwb_pw_link_end_request(l, now_us); /* an exchange still open here ended without an answer */
  const int idx = uwb_pw_find_peer(&l->agent, target);
  uwb_pos_estimate_t est;
  float z_m = 0.0f;
  /* The link's working storage (static), not the deck task's stack: no
   * responder step is in progress while we poll. */
  ref_predict(l, now_us);
  if (idx < 0 || !read_prior(l, ops, ctx, &est, &z_m)) {
    l->cnt.plain++;
    return false;
  }
  uwb_pw_link_clock(l, now_us);
  pw_untold(l, &est);
  if (l->full) uwb_pw_condition_on_position(&l->agent, l->P);
  if (uwb_pw_begin(&l->agent, (uint16_t)idx, seq, l->x, l->P, &l->rq) != UWB_PW_OK) {
    l->cnt.plain++;
    return false;
  }
  uwb_pw_request_to_wire(&l->rq, &l->scratch_req_a, &l->final_msg);
  l->pending = 1;
  return true;
}

bool uwb_pw_link_poll(uwb_pw_link_t *l, uint64_t now_us, uint8_t poller, const uwb_pw_req_a_msg_t *req_a) {
  uwb_pw_link_clock(l, now_us);
  /* The requester's gen settles our own open question on this pair first;
   * if it cannot (the requester is unresolved too), stay silent: it then
   * sends no Final and the two ends are never both uncertain. */
  uwb_pw_observe(&l->agent, req_a->h.sender_id, req_a->h.gen, req_a->h.flags);
  const int idx = uwb_pw_find_peer(&l->agent, poller);
  if (idx < 0 || !uwb_pw_can_answer(&l->agent, poller)) {
    l->cnt.silent++;
    return false;
  }
  l->req_a = *req_a;
  l->have_req_a = 1;
  return true;
}

void uwb_pw_link_answer(uwb_pw_link_t *l, uint64_t now_us, uint8_t sender, uint8_t gen, uint8_t flags) {
  uwb_pw_link_clock(l, now_us);
  uwb_pw_observe(&l->agent, sender, gen, flags);
}

uwb_pw_status_t uwb_pw_link_respond(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, uint64_t now_us,
                                    float range_m, float sigma_twr_m, uint8_t requester, uwb_pw_handoff_t *ho) {
  uwb_pos_estimate_t self;
  float z_m;
  ho->step = UWB_STEP_NO_OWN_EST;
  ho->queued = false;
  ref_predict(l, now_us);
  const bool have_self = read_prior(l, ops, ctx, &self, &z_m);
  memset(&l->rep, 0, sizeof l->rep);
  uwb_pw_link_clock(l, now_us);
  if (have_self) pw_untold(l, &self);
  if (have_self && l->full) uwb_pw_condition_on_position(&l->agent, l->P);
  const uwb_pw_status_t st =
      uwb_pw_respond_staged(&l->agent, &l->rq, (uwb_real)range_m, (uwb_real)sigma_twr_m, have_self ? l->x : NULL,
                            have_self ? l->P : NULL, &l->rep, &l->half, &l->staged);
  if (st == UWB_PW_OK) {
    /* Committed only once our half is in the estimator's queue; if it is not,
     * the Report stays a refusal and the requester applies nothing either. */
    if (hand_off(l, ops, ctx, &self, z_m, requester, ho)) {
      uwb_pw_commit(&l->agent, &l->staged, &l->rep);
    } else {
      l->staged.valid = 0;
      l->agent.count.refused++;
    }
  }
  return st;
}

uwb_pw_status_t uwb_pw_link_report(uwb_pw_link_t *l, const uwb_peer_twr_ops_t *ops, void *ctx, uint64_t now_us,
                                   float sigma_twr_m, uwb_pw_handoff_t *ho) {
  const uwb_pw_report_t *rep = &l->rep;
  ho->step = UWB_STEP_NO_OWN_EST;
  ho->queued = false;
  const int idx = uwb_pw_find_peer(&l->agent, rep->sender_id);
  const uint8_t gen_before = idx >= 0 ? l->agent.peers[idx].gen : 0u;
  const uint8_t unresolved_before = idx >= 0 ? l->agent.peers[idx].unresolved : 0u;
  uwb_pos_estimate_t self;
  float z_m;
  ref_predict(l, now_us);
  if (!read_prior(l, ops, ctx, &self, &z_m)) {
    /* No estimate to apply our half to: leave the pair unresolved as if the
     * Report were lost. If the peer committed, the pair's cross-covariance is
     * the same with its half alone, and its next gen says so. */
    l->pending = 2;
    uwb_pw_link_end_request(l, now_us);
    return UWB_PW_BAD_ARG;
  }
  l->pending = 0;
  uwb_pw_link_clock(l, now_us);
  pw_untold(l, &self);
  if (l->full) uwb_pw_condition_on_position(&l->agent, l->P);
  const uwb_pw_status_t st = uwb_pw_finish_staged(&l->agent, rep, (uwb_real)sigma_twr_m, l->P, &l->half, &l->staged);
  if (st == UWB_PW_OK) {
    /* The peer applied its half. Ours corrects the other factors only once it
     * is queued; if not, the factors stay those of a filter without it. */
    if (hand_off(l, ops, ctx, &self, z_m, rep->sender_id, ho)) {
      uwb_pw_commit(&l->agent, &l->staged, NULL);
    } else {
      l->staged.valid = 0;
    }
  } else if (st == UWB_PW_NAK) {
    l->cnt.naks++;
    /* A refusal with a count that no lost frame explains: the peer's factors
     * restarted (reboot, reconfiguration). Its new estimate is independent of
     * ours, so zeroing our factor (Sigma = sigma_ij sigma_ji^T = 0) and taking
     * its count re-synchronises the pair. */
    if (idx >= 0 && !unresolved_before && rep->gen != gen_before && !l->agent.peers[idx].unresolved) {
      memset(l->agent.peers[idx].sigma, 0, sizeof l->agent.peers[idx].sigma);
      l->agent.peers[idx].gen = rep->gen;
      l->cnt.resets++;
    }
  }
  return st;
}
