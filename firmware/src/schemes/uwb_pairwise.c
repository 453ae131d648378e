/* Pairwise cross-covariance tracking (SPEC.md §5.2; Luft, Schubert,
 * Roumeliotis, Burgard 2018, IJRR, "Luft" below). Every formula line cites
 * the step of the paper it implements; the protocol around lost frames is
 * this project's (see uwb_pairwise.h and docs/ranging.md). */
#include "uwb_pairwise.h"

#include <math.h>
#include <string.h>

#include "uwb_scheme.h" /* UWB_SCHEME_COINCIDENT_EPS_M */

#ifdef UWB_REAL_IS_FLOAT
#define PW_SQRT(x) sqrtf(x)
#else
#define PW_SQRT(x) sqrt(x)
#endif

#define N UWB_PW_N
#define NN UWB_PW_NN
#define ZERO ((uwb_real)0)
#define ONE ((uwb_real)1)
#define HALF ((uwb_real)0.5)

static void mat_identity(uwb_real *m) {
  memset(m, 0, sizeof(uwb_real) * NN);
  for (int i = 0; i < N; i++) m[i * N + i] = ONE;
}

/* ---- operators applied to every own-side matrix (factors, alt, T) ---- */

typedef void (*row_op_fn)(uwb_real *m, const void *ctx);

static void for_each_own_matrix(uwb_pw_agent_t *a, row_op_fn op, const void *ctx, int skip_peer) {
  for (int j = 0; j < (int)a->n_peers; j++) {
    if (j == skip_peer) continue;
    op(a->peers[j].sigma, ctx);
    if (a->peers[j].unresolved) op(a->peers[j].alt, ctx);
  }
  if (a->pending.active && (int)a->pending.peer != skip_peer) op(a->pending.T, ctx);
}

static void op_cvb(uwb_real *m, const void *ctx) {
  const uwb_real dt = *(const uwb_real *)ctx;
  const uwb_real c = HALF * dt * dt;
  /* Luft propagation: sigma_ij <- Phi_i sigma_ij, with Phi_i the EKF's F:
   * rows p += dt rows v - dt^2/2 rows b, then rows v -= dt rows b (whole rows: contiguous) */
  for (int r = 0; r < 2; r++) {
    uwb_real *p = &m[r * N], *v = &m[(2 + r) * N];
    const uwb_real *b = &m[(4 + r) * N];
    for (int col = 0; col < N; col++) {
      p[col] += dt * v[col] - c * b[col];
      v[col] -= dt * b[col];
    }
  }
}

/* F(a) F(b) = F(a + b) for this model (exactly, in exact arithmetic), so the
 * predictions are summed and applied once, before anything reads or changes
 * the factors: a 250 Hz prediction costs an addition, not a pass per factor. */
static void flush(uwb_pw_agent_t *a) {
  if (a->pending_dt_s == ZERO) return;
  const uwb_real dt = a->pending_dt_s;
  a->pending_dt_s = ZERO;
  for_each_own_matrix(a, op_cvb, &dt, -1);
}

void uwb_pw_predict_cvb(uwb_pw_agent_t *a, uwb_real dt_s) {
  if (a == NULL) return;
  a->pending_dt_s += dt_s;
  a->since_s += dt_s;
}

void uwb_pw_flush(uwb_pw_agent_t *a) {
  if (a != NULL) flush(a);
}

static void op_left(uwb_real *m, const void *ctx) {
  const uwb_real *A = (const uwb_real *)ctx;
  uwb_real out[NN];
  for (int r = 0; r < N; r++) {
    for (int col = 0; col < N; col++) {
      uwb_real s = ZERO;
      for (int k = 0; k < N; k++) s += A[r * N + k] * m[k * N + col];
      out[r * N + col] = s;
    }
  }
  memcpy(m, out, sizeof out);
}

void uwb_pw_apply_left(uwb_pw_agent_t *a, const uwb_real *A) {
  if (a == NULL || A == NULL) return;
  flush(a);
  /* Luft propagation with a general Phi_i: sigma_ij <- Phi_i sigma_ij */
  for_each_own_matrix(a, op_left, A, -1);
}

/* m <- m - u (v^T m) / s: a rank-one left operator (I - u v^T / s); inv_s = 1 / s. */
typedef struct {
  const uwb_real *u, *v;
  uwb_real inv_s;
} rank1_t;

static void op_rank1(uwb_real *m, const void *ctx) {
  const rank1_t *r1 = (const rank1_t *)ctx;
  /* f = (v^T m) / s, then m -= u f: whole rows, no branches (the compiler vectorises the columns) */
  uwb_real f[N];
  for (int col = 0; col < N; col++) f[col] = ZERO;
  for (int k = 0; k < N; k++) {
    const uwb_real vk = r1->v[k];
    const uwb_real *row = &m[k * N];
    for (int col = 0; col < N; col++) f[col] += vk * row[col];
  }
  for (int col = 0; col < N; col++) f[col] *= r1->inv_s;
  for (int r = 0; r < N; r++) {
    const uwb_real ur = r1->u[r];
    uwb_real *row = &m[r * N];
    for (int col = 0; col < N; col++) row[col] -= ur * f[col];
  }
}

void uwb_pw_private_update(uwb_pw_agent_t *a, const uwb_real *k, const uwb_real *h) {
  if (a == NULL || k == NULL || h == NULL) return;
  flush(a);
  /* Luft private update: sigma_ij <- (I - K_i H_i) sigma_ij */
  const rank1_t r1 = {k, h, ONE};
  for_each_own_matrix(a, op_rank1, &r1, -1);
}

/* rows 2..5 <- G rows 0..1 (G: 4 x 2, row-major) */
static void op_condition(uwb_real *m, const void *ctx) {
  const uwb_real *G = (const uwb_real *)ctx;
  for (int r = 2; r < N; r++) {
    const uwb_real g0 = G[2 * (r - 2)], g1 = G[2 * (r - 2) + 1];
    for (int col = 0; col < N; col++) m[r * N + col] = g0 * m[col] + g1 * m[N + col];
  }
}

int uwb_pw_condition_on_position(uwb_pw_agent_t *a, const uwb_real *P) {
  if (a == NULL || P == NULL) return -1;
  const uwb_real pxx = P[0], pxy = HALF * (P[1] + P[N]), pyy = P[N + 1];
  const uwb_real det = pxx * pyy - pxy * pxy;
  if (!(pxx > ZERO) || !(det > ZERO) || !isfinite(det)) return -1;
  /* G = P[vb, p] P[p, p]^{-1} (Luft's conditional: e_vb = G e_p + a part independent of the peers) */
  uwb_real G[2 * (N - 2)];
  for (int r = 2; r < N; r++) {
    const uwb_real c0 = P[r * N + 0], c1 = P[r * N + 1];
    G[2 * (r - 2)] = (c0 * pyy - c1 * pxy) / det;
    G[2 * (r - 2) + 1] = (c1 * pxx - c0 * pxy) / det;
    if (!isfinite(G[2 * (r - 2)]) || !isfinite(G[2 * (r - 2) + 1])) return -1;
  }
  flush(a);
  for_each_own_matrix(a, op_condition, G, -1);
  return 0;
}

int uwb_pw_gain(const uwb_real *P, const uwb_real *h, uwb_real r, uwb_real *k) {
  if (P == NULL || h == NULL || k == NULL) return -1;
  uwb_real ph[N];
  uwb_real s = r;
  for (int i = 0; i < N; i++) {
    ph[i] = ZERO;
    for (int c = 0; c < N; c++) ph[i] += P[i * N + c] * h[c];
  }
  for (int i = 0; i < N; i++) s += h[i] * ph[i];
  if (!(s > ZERO) || !isfinite(s)) return -1;
  for (int i = 0; i < N; i++) k[i] = ph[i] / s;
  return 0;
}

/* w = P^{-1} c by Cholesky (P symmetric positive definite). 0 ok, -1 not PD. */
static int chol_solve(const uwb_real *P, const uwb_real *c, uwb_real *w) {
  uwb_real L[NN];
  memset(L, 0, sizeof L);
  for (int i = 0; i < N; i++) {
    for (int j = 0; j <= i; j++) {
      uwb_real s = HALF * (P[i * N + j] + P[j * N + i]);
      for (int k = 0; k < j; k++) s -= L[i * N + k] * L[j * N + k];
      if (i == j) {
        if (!(s > ZERO) || !isfinite(s)) return -1;
        L[i * N + i] = PW_SQRT(s);
      } else {
        L[i * N + j] = s / L[j * N + j];
      }
    }
  }
  uwb_real y[N];
  for (int i = 0; i < N; i++) {
    uwb_real s = c[i];
    for (int k = 0; k < i; k++) s -= L[i * N + k] * y[k];
    y[i] = s / L[i * N + i];
  }
  for (int i = N - 1; i >= 0; i--) {
    uwb_real s = y[i];
    for (int k = i + 1; k < N; k++) s -= L[k * N + i] * w[k];
    w[i] = s / L[i * N + i];
  }
  for (int i = 0; i < N; i++)
    if (!isfinite(w[i])) return -1;
  return 0;
}

/* ---- the relative (range) update, seen from agent a ranging with b ---- */

typedef struct {
  uwb_real u[2];  /* unit vector p_a - p_b between the estimates */
  uwb_real c[N];  /* Cov(e_a, innovation) */
  uwb_real s;     /* innovation variance */
  uwb_real nu;    /* innovation z - h */
} joint_terms_t;

/* This agent's CI weight for its next range (docs/ranging.md, "Consistency
 * beyond two agents"): omega_i = min(1, dt_i / W), W = window_s (n_peers - 1),
 * dt_i the time since its previous range, so the ranges of any W weigh at
 * most one in total (covariance intersection over the ranges that may carry
 * the same shared information; the more third parties, the more of it).
 * 1 with a single peer (no third party: Luft is exact) or window 0. Rounded
 * to float: both ends must use the value the frames carry. */
static uwb_real own_weight(const uwb_pw_agent_t *a) {
  if (a->n_peers <= 1u || !(a->window_s > ZERO)) return ONE;
  uwb_real w = a->since_s / (a->window_s * (uwb_real)(a->n_peers - 1u));
  if (!(w >= (uwb_real)UWB_PW_OMEGA_MIN)) w = (uwb_real)UWB_PW_OMEGA_MIN; /* also NaN */
  if (w > ONE) w = ONE;
  return (uwb_real)(float)w;
}

static int omega_valid(uwb_real w) { return w > ZERO && w <= ONE; }

/* Luft relative update on the joint state [x_a; x_b] with the SPEC §5.1 range
 * row H = [u^T 0 | -u^T 0]; only the pieces agent a needs:
 *   sa: a's factor toward b (N x N); sb_pos: rows px, py of b's factor toward a;
 *   omega: the pair's CI weight (1: Luft's update exactly);
 *   second_order: the range's second-order term (Gaussian second-order filter): with e the
 *   relative position error and s_perp = Var(e across the line of sight), |d u + e| =
 *   d + u^T e + e_perp^2 / (2 d) + ..., so E[z] = d + s_perp / (2 d) and the innovation's variance
 *   gains s_perp^2 / (2 d^2) (Var of e_perp^2 / (2 d)); Cov(e, nu) is unchanged (no third
 *   moments). Once s_perp is comparable to d^2 the first-order update moves the estimate
 *   along the wrong line of sight and shrinks the covariance across it. */
static uwb_pw_status_t joint_terms(const uwb_real *xa, const uwb_real *Pa, const uwb_real *sa, uwb_real xb,
                                   uwb_real yb, uwb_real pbxx, uwb_real pbxy, uwb_real pbyy,
                                   const uwb_real sb_pos[2][N], uwb_real z, uwb_real r, uwb_real omega,
                                   int second_order, joint_terms_t *t) {
  /* §5: u = (x_a - x_b) / |x_a - x_b| between the estimates; h = |x_a - x_b| */
  const uwb_real dx = xa[0] - xb, dy = xa[1] - yb;
  const uwb_real d = PW_SQRT(dx * dx + dy * dy);
  if (!isfinite(d)) return UWB_PW_SKIP_NONFINITE;
  if (d < UWB_SCHEME_COINCIDENT_EPS_M) return UWB_PW_SKIP_COINCIDENT;
  t->u[0] = dx / d;
  t->u[1] = dy / d;
  const uwb_real ux = t->u[0], uy = t->u[1];
  /* g_b = sigma_b[pos,:]^T u, so Sigma_ab H_b^T = -sigma_a g_b (Luft: Sigma_ab = sigma_ab sigma_ba^T) */
  uwb_real gb[N];
  for (int k = 0; k < N; k++) gb[k] = sb_pos[0][k] * ux + sb_pos[1][k] * uy;
  /* c_a = Sigma_aa H_a^T + Sigma_ab H_b^T = P_a[:,pos] u - sigma_a g_b */
  for (int m = 0; m < N; m++) {
    uwb_real sg = ZERO;
    for (int k = 0; k < N; k++) sg += sa[m * N + k] * gb[k];
    t->c[m] = Pa[m * N + 0] * ux + Pa[m * N + 1] * uy - sg;
  }
  /* S = H_a Sigma_aa H_a^T + H_b Sigma_bb H_b^T + 2 H_a Sigma_ab H_b^T + R (Luft), with the two
   * marginal terms divided by the CI weight (docs/ranging.md): S = (s_aa + s_bb) / omega - 2 s_ab + R.
   * Both ends compute the same S, so the pair's bookkeeping below is that of an exact update with
   * the larger noise R + (1/omega - 1)(s_aa + s_bb): the believed joint stays a valid covariance. */
  const uwb_real s_aa = Pa[0] * ux * ux + (Pa[1] + Pa[N]) * ux * uy + Pa[N + 1] * uy * uy;
  const uwb_real s_bb = pbxx * ux * ux + ((uwb_real)2) * pbxy * ux * uy + pbyy * uy * uy;
  uwb_real s_ab = ZERO;
  for (int k = 0; k < N; k++) s_ab += (ux * sa[0 * N + k] + uy * sa[1 * N + k]) * gb[k];
  t->s = (s_aa + s_bb) / omega - ((uwb_real)2) * s_ab + r;
  /* innovation z - h(x) */
  t->nu = z - d;
  if (second_order) { /* the same quadratic form across the line of sight, e_perp = (-uy, ux) */
    const uwb_real ex = -uy, ey = ux;
    const uwb_real p_aa = Pa[0] * ex * ex + (Pa[1] + Pa[N]) * ex * ey + Pa[N + 1] * ey * ey;
    const uwb_real p_bb = pbxx * ex * ex + ((uwb_real)2) * pbxy * ex * ey + pbyy * ey * ey;
    uwb_real p_ab = ZERO;
    for (int k = 0; k < N; k++)
      p_ab += (ex * sa[0 * N + k] + ey * sa[1 * N + k]) * (sb_pos[0][k] * ex + sb_pos[1][k] * ey);
    const uwb_real s_perp = (p_aa + p_bb) / omega - ((uwb_real)2) * p_ab;
    if (s_perp > ZERO) {
      t->nu -= s_perp / (((uwb_real)2) * d);
      t->s += s_perp * s_perp / (((uwb_real)2) * d * d);
    }
  }
  if (!isfinite(t->s) || !(t->s > ZERO) || !isfinite(t->nu)) return UWB_PW_SKIP_NONFINITE;
  for (int m = 0; m < N; m++)
    if (!isfinite(t->c[m])) return UWB_PW_SKIP_NONFINITE;
  return UWB_PW_OK;
}

/* Own half of the joint update with Cov(e_now, nu) = c (Luft relative update,
 * marginal of agent a: K_a = c / S, P_a+ = P_a - c c^T / S), handed to the host
 * as one equivalent scalar measurement of its own state: with w = P^{-1} c,
 * H = w^T, R = S - c^T w (> 0: the variance of nu that e_a does not explain),
 * the host's standard update gives P H^T = c and H P H^T + R = S, i.e. exactly
 * K = c / S. Then the factors toward everybody else, skip_peer excepted:
 * Luft: sigma_ak <- Sigma_aa+ Sigma_aa^{-1} sigma_ak = (I - c w^T / S) sigma_ak. */
/* Our half as a scalar measurement; the correction of the other factors it
 * implies (I - c w^T / s) is staged, applied by uwb_pw_commit. */
static uwb_pw_status_t own_half(const uwb_real *c, const uwb_real *w, uwb_real s, uwb_real nu, int skip_peer,
                                uwb_pw_scalar_t *upd, uwb_pw_staged_t *st) {
  uwb_real cw = ZERO;
  for (int i = 0; i < N; i++) cw += c[i] * w[i];
  const uwb_real r = s - cw;
  if (!(r > ZERO) || !isfinite(r)) return UWB_PW_SKIP_NONFINITE;
  upd->innovation = nu;
  for (int i = 0; i < N; i++) upd->h[i] = w[i];
  upd->r = r;
  memcpy(st->c, c, sizeof st->c);
  memcpy(st->w, w, sizeof st->w);
  st->s = s;
  st->peer = (uint16_t)skip_peer;
  return UWB_PW_OK;
}

static void resolve(uwb_pw_agent_t *a, uwb_pw_peer_t *p, uint8_t their_gen) {
  if (!p->unresolved) return;
  if (their_gen == (uint8_t)(p->gen + 1u)) {
    memcpy(p->sigma, p->alt, sizeof p->sigma); /* the peer applied that range: our factor is the reset one */
    p->gen = their_gen;
    a->count.resolved_committed++;
  } else if (their_gen == p->gen) {
    a->count.resolved_not++;
  } else {
    a->count.desync++;
  }
  p->unresolved = 0;
}

/* ---- public API ---- */

void uwb_pw_agent_init(uwb_pw_agent_t *a, uint8_t self_id, uwb_pw_peer_t *peers, uint16_t n_peers,
                       const uint8_t *peer_ids) {
  if (a == NULL) return;
  memset(a, 0, sizeof *a);
  a->self_id = self_id;
  a->n_peers = n_peers;
  a->peers = peers;
  a->window_s = (uwb_real)UWB_PW_CI_WINDOW_S;
  a->since_s = a->window_s * (uwb_real)(n_peers > 0u ? n_peers : 1u); /* a full window: the first range weighs 1 */
  for (uint16_t j = 0; j < n_peers && peers != NULL && peer_ids != NULL; j++) {
    memset(&peers[j], 0, sizeof peers[j]); /* Luft initialisation: independent priors, sigma_ij = 0 */
    peers[j].peer_id = peer_ids[j];
  }
}

int uwb_pw_find_peer(const uwb_pw_agent_t *a, uint8_t id) {
  if (a == NULL || a->peers == NULL) return -1;
  for (int j = 0; j < (int)a->n_peers; j++)
    if (a->peers[j].peer_id == id) return j;
  return -1;
}

void uwb_pw_observe(uwb_pw_agent_t *a, uint8_t peer_id, uint8_t gen, uint8_t flags) {
  const int j = uwb_pw_find_peer(a, peer_id);
  if (j < 0 || (flags & UWB_PW_FLAG_UNRESOLVED)) return; /* an unresolved sender's count is not certain */
  flush(a);
  resolve(a, &a->peers[j], gen);
}

int uwb_pw_can_answer(const uwb_pw_agent_t *a, uint8_t peer_id) {
  const int j = uwb_pw_find_peer(a, peer_id);
  return j >= 0 && !a->peers[j].unresolved;
}

uwb_pw_status_t uwb_pw_begin(uwb_pw_agent_t *a, uint16_t peer, uint8_t seq, const uwb_real *x, const uwb_real *P,
                             uwb_pw_request_t *out) {
  if (a == NULL || x == NULL || P == NULL || out == NULL || peer >= a->n_peers) return UWB_PW_BAD_ARG;
  if (a->pending.active) return UWB_PW_BUSY;
  flush(a);
  const uwb_pw_peer_t *p = &a->peers[peer];
  uwb_pw_pending_t *pd = &a->pending;
  pd->active = 1;
  pd->peer = peer;
  pd->seq = seq;
  pd->gen = p->gen;
  memcpy(pd->x0, x, sizeof pd->x0);
  memcpy(pd->P0, P, sizeof pd->P0);
  memcpy(pd->sigma0, p->sigma, sizeof pd->sigma0);
  mat_identity(pd->T);

  out->sender_id = a->self_id;
  out->dest_id = p->peer_id;
  out->seq = seq;
  out->gen = p->gen;
  out->flags = p->unresolved ? UWB_PW_FLAG_UNRESOLVED : 0u;
  out->x_m = x[0];
  out->y_m = x[1];
  for (int m = 0; m < N; m++) {
    out->pcol[m][0] = P[m * N + 0];
    out->pcol[m][1] = P[m * N + 1];
  }
  memcpy(out->sigma, p->sigma, sizeof out->sigma);
  out->omega = own_weight(a);
  return UWB_PW_OK;
}

static void fill_report_header(const uwb_pw_agent_t *a, const uwb_pw_peer_t *p, const uwb_pw_request_t *req,
                               uwb_real range_m, const uwb_real *x, const uwb_real *P, uwb_pw_report_t *out) {
  out->sender_id = a->self_id;
  out->dest_id = req->sender_id;
  out->seq = req->seq;
  out->gen = p != NULL ? p->gen : 0u;
  out->flags = 0u;
  out->range_m = range_m;
  out->x_m = x != NULL ? x[0] : ZERO;
  out->y_m = x != NULL ? x[1] : ZERO;
  out->pxx_m2 = P != NULL ? P[0] : ZERO;
  out->pxy_m2 = P != NULL ? HALF * (P[1] + P[N]) : ZERO;
  out->pyy_m2 = P != NULL ? P[N + 1] : ZERO;
  out->omega = ONE; /* set to the weight applied when we commit */
  for (int k = 0; k < N; k++) {
    out->sigma_pos[0][k] = p != NULL ? p->sigma[0 * N + k] : ZERO;
    out->sigma_pos[1][k] = p != NULL ? p->sigma[1 * N + k] : ZERO;
  }
}

uwb_pw_status_t uwb_pw_respond_staged(uwb_pw_agent_t *a, const uwb_pw_request_t *req, uwb_real range_m,
                                      uwb_real sigma_twr_m, const uwb_real *x, const uwb_real *P,
                                      uwb_pw_report_t *out, uwb_pw_scalar_t *upd, uwb_pw_staged_t *stg) {
  if (a == NULL || req == NULL || out == NULL || stg == NULL) return UWB_PW_BAD_ARG;
  stg->valid = 0;
  flush(a);
  const int j = uwb_pw_find_peer(a, req->sender_id);
  uwb_pw_peer_t *p = j >= 0 ? &a->peers[j] : NULL;
  if (p != NULL && p->unresolved && !(req->flags & UWB_PW_FLAG_UNRESOLVED)) {
    resolve(a, p, req->gen); /* the requester's count is certain: settle ours first */
  }
  fill_report_header(a, p, req, range_m, x, P, out); /* our values before the update */
  if (p == NULL || x == NULL || P == NULL || upd == NULL || req->dest_id != a->self_id || !(sigma_twr_m > ZERO) ||
      !(range_m >= ZERO) || !omega_valid(req->omega)) {
    a->count.refused++;
    return UWB_PW_BAD_ARG;
  }
  /* Refuse what would break the pair's bookkeeping: both ends uncertain, a
   * request whose factor does not belong to our count (the requester sent the
   * not-committed candidate while we did commit: our gen tells it so), or an
   * exchange of ours with the same peer still in flight. */
  if (p->unresolved || req->gen != p->gen || (a->pending.active && a->pending.peer == (uint16_t)j)) {
    if (req->gen != p->gen && !(req->flags & UWB_PW_FLAG_UNRESOLVED)) a->count.desync++;
    a->count.refused++;
    return UWB_PW_REFUSED;
  }

  uwb_real sb_pos[2][N];
  for (int k = 0; k < N; k++) {
    sb_pos[0][k] = req->sigma[0 * N + k];
    sb_pos[1][k] = req->sigma[1 * N + k];
  }
  const uwb_real r = sigma_twr_m * sigma_twr_m;
  /* The pair's weight: the smaller of the two ends' (each end's ranges within a window weigh at most one). */
  const uwb_real mine = own_weight(a);
  const uwb_real omega = req->omega < mine ? req->omega : mine;
  joint_terms_t t;
  uwb_pw_status_t st = joint_terms(x, P, p->sigma, req->x_m, req->y_m, req->pcol[0][0],
                                   HALF * (req->pcol[0][1] + req->pcol[1][0]), req->pcol[1][1], sb_pos, range_m, r,
                                   omega, a->second_order, &t);
  uwb_real w[N];
  if (st == UWB_PW_OK && chol_solve(P, t.c, w) != 0) st = UWB_PW_SKIP_NONFINITE;
  if (st != UWB_PW_OK) {
    a->count.refused++;
    return st;
  }

  /* Luft relative update, cross term: Sigma_ab+ = Sigma_ab - c_a c_b^T / S, with
   * c_b = Cov(e_b, nu) = -P_b[:,pos] u + sigma_b (sigma_a[pos,:]^T u) (b's view, u_b = -u). */
  uwb_real ga[N], cb[N];
  uwb_real *cross = stg->cross; /* staged: the caller's storage, not this frame */
  for (int k = 0; k < N; k++) ga[k] = p->sigma[0 * N + k] * t.u[0] + p->sigma[1 * N + k] * t.u[1];
  for (int m = 0; m < N; m++) {
    uwb_real sg = ZERO;
    for (int k = 0; k < N; k++) sg += req->sigma[m * N + k] * ga[k];
    cb[m] = -(req->pcol[m][0] * t.u[0] + req->pcol[m][1] * t.u[1]) + sg;
  }
  for (int m = 0; m < N; m++) {
    for (int n = 0; n < N; n++) {
      uwb_real s = ZERO;
      for (int k = 0; k < N; k++) s += p->sigma[m * N + k] * req->sigma[n * N + k];
      cross[m * N + n] = s - t.c[m] * cb[n] / t.s;
    }
  }
  for (int m = 0; m < NN; m++) {
    if (!isfinite(cross[m])) {
      a->count.refused++;
      return UWB_PW_SKIP_NONFINITE;
    }
  }
  /* Staged for uwb_pw_commit: own marginal (by the host), the other peers'
   * factors, then this pair's factor. Luft: the responder keeps the full
   * cross-covariance (sigma_ab <- Sigma_ab+), the requester resets its factor
   * to the identity. */
  st = own_half(t.c, w, t.s, t.nu, j, upd, stg);
  if (st != UWB_PW_OK) {
    a->count.refused++;
    return st;
  }
  stg->omega = omega;
  stg->responder = 1;
  stg->valid = 1;
  return UWB_PW_OK;
}

void uwb_pw_commit(uwb_pw_agent_t *a, uwb_pw_staged_t *stg, uwb_pw_report_t *out) {
  if (a == NULL || stg == NULL || !stg->valid || stg->peer >= a->n_peers) return;
  stg->valid = 0;
  const rank1_t r1 = {stg->c, stg->w, ONE / stg->s};
  for_each_own_matrix(a, op_rank1, &r1, (int)stg->peer);
  a->since_s = ZERO;
  if (stg->responder) {
    uwb_pw_peer_t *p = &a->peers[stg->peer];
    memcpy(p->sigma, stg->cross, sizeof p->sigma);
    p->gen = (uint8_t)(p->gen + 1u);
    if (out != NULL) {
      out->flags = UWB_PW_FLAG_COMMITTED;
      out->omega = stg->omega; /* the requester's half must use the same S */
    }
    a->count.committed_as_responder++;
  } else {
    a->count.committed_as_requester++;
  }
}

uwb_pw_status_t uwb_pw_respond(uwb_pw_agent_t *a, const uwb_pw_request_t *req, uwb_real range_m,
                               uwb_real sigma_twr_m, const uwb_real *x, const uwb_real *P, uwb_pw_report_t *out,
                               uwb_pw_scalar_t *upd) {
  uwb_pw_staged_t st;
  const uwb_pw_status_t rc = uwb_pw_respond_staged(a, req, range_m, sigma_twr_m, x, P, out, upd, &st);
  if (rc == UWB_PW_OK) uwb_pw_commit(a, &st, out);
  return rc;
}

uwb_pw_status_t uwb_pw_finish_staged(uwb_pw_agent_t *a, const uwb_pw_report_t *rep, uwb_real sigma_twr_m,
                                     const uwb_real *P, uwb_pw_scalar_t *upd, uwb_pw_staged_t *stg) {
  if (a == NULL || rep == NULL || P == NULL || upd == NULL || stg == NULL || !(sigma_twr_m > ZERO)) return UWB_PW_BAD_ARG;
  stg->valid = 0;
  uwb_pw_pending_t *pd = &a->pending;
  if (!pd->active) return UWB_PW_STALE;
  flush(a);
  uwb_pw_peer_t *p = &a->peers[pd->peer];
  if (rep->sender_id != p->peer_id || rep->dest_id != a->self_id || rep->seq != pd->seq) return UWB_PW_STALE;

  if (!(rep->flags & UWB_PW_FLAG_COMMITTED)) {
    /* Refused: nothing changed at the peer; its gen settles an open question. */
    if (p->unresolved) {
      resolve(a, p, rep->gen);
    } else if (rep->gen != p->gen) {
      a->count.desync++;
    }
    pd->active = 0;
    a->count.nak_received++;
    return UWB_PW_NAK;
  }
  /* The responder committed on our snapshot's gen: it had not applied our
   * previous lost exchange (otherwise it would have refused). */
  if (p->unresolved) resolve(a, p, rep->gen);
  if (rep->gen != pd->gen) a->count.desync++;

  joint_terms_t t;
  uwb_pw_status_t st = UWB_PW_SKIP_NONFINITE; /* a committed report with an invalid weight: our half cannot match */
  if (omega_valid(rep->omega)) {
    st = joint_terms(pd->x0, pd->P0, pd->sigma0, rep->x_m, rep->y_m, rep->pxx_m2, rep->pxy_m2, rep->pyy_m2,
                     rep->sigma_pos, rep->range_m, sigma_twr_m * sigma_twr_m, rep->omega, a->second_order, &t);
  }
  /* The snapshot's Cov(e_0, nu) carried to now: Cov(e_now, nu) = T c_0. */
  uwb_real c_now[N], w[N];
  if (st == UWB_PW_OK) {
    for (int m = 0; m < N; m++) {
      uwb_real s = ZERO;
      for (int k = 0; k < N; k++) s += pd->T[m * N + k] * t.c[k];
      c_now[m] = s;
    }
    if (chol_solve(P, c_now, w) != 0) st = UWB_PW_SKIP_NONFINITE;
  }
  if (st == UWB_PW_OK) st = own_half(c_now, w, t.s, t.nu, (int)pd->peer, upd, stg);
  /* Whether or not we apply our half, the peer applied its own: the
   * cross-covariance is Sigma_ab+ (the same either way), held by the peer. */
  memcpy(p->sigma, pd->T, sizeof p->sigma);
  p->gen = (uint8_t)(p->gen + 1u);
  pd->active = 0;
  if (st == UWB_PW_OK) {
    stg->responder = 0;
    stg->omega = rep->omega;
    stg->valid = 1;
  }
  return st;
}

uwb_pw_status_t uwb_pw_finish(uwb_pw_agent_t *a, const uwb_pw_report_t *rep, uwb_real sigma_twr_m, const uwb_real *P,
                              uwb_pw_scalar_t *upd) {
  uwb_pw_staged_t st;
  const uwb_pw_status_t rc = uwb_pw_finish_staged(a, rep, sigma_twr_m, P, upd, &st);
  if (rc == UWB_PW_OK) uwb_pw_commit(a, &st, NULL);
  return rc;
}

void uwb_pw_abort(uwb_pw_agent_t *a, int final_sent) {
  if (a == NULL || !a->pending.active) return;
  flush(a);
  uwb_pw_peer_t *p = &a->peers[a->pending.peer];
  if (final_sent) {
    if (p->unresolved) {
      /* A second open question on the same pair: the next gen cannot tell the
       * two apart. The host must settle the first (Answer's gen) before sending a Final. */
      a->count.desync++;
    }
    /* If the peer committed, Cov(e_now, e_peer+) = T Sigma_ab+ and it holds Sigma_ab+: our factor is T. */
    memcpy(p->alt, a->pending.T, sizeof p->alt);
    p->unresolved = 1;
  }
  a->pending.active = 0;
  a->count.lost++;
}

int uwb_pw_apply_scalar(const uwb_pw_scalar_t *u, uwb_real *x, uwb_real *P) {
  if (u == NULL || x == NULL || P == NULL) return -1;
  uwb_real k[N];
  if (uwb_pw_gain(P, u->h, u->r, k) != 0) return -1;
  uwb_real ph[N];
  for (int i = 0; i < N; i++) {
    ph[i] = ZERO;
    for (int c = 0; c < N; c++) ph[i] += P[i * N + c] * u->h[c];
  }
  for (int i = 0; i < N; i++) x[i] += k[i] * u->innovation;
  /* Joseph form with the optimal gain: P - k (P h)^T - (P h) k^T + k S k^T = P - k (P h)^T */
  for (int i = 0; i < N; i++) {
    for (int j = i; j < N; j++) {
      const uwb_real v = HALF * (P[i * N + j] + P[j * N + i]) - HALF * (k[i] * ph[j] + ph[i] * k[j]);
      P[i * N + j] = v;
      P[j * N + i] = v;
    }
  }
  return 0;
}

void uwb_pw_cross_cov(const uwb_real *sigma_ij, const uwb_real *sigma_ji, uwb_real *out) {
  if (sigma_ij == NULL || sigma_ji == NULL || out == NULL) return;
  for (int m = 0; m < N; m++) {
    for (int n = 0; n < N; n++) {
      uwb_real s = ZERO;
      for (int k = 0; k < N; k++) s += sigma_ij[m * N + k] * sigma_ji[n * N + k];
      out[m * N + n] = s;
    }
  }
}

/* ---- wire conversion ---- */

void uwb_pw_request_to_wire(const uwb_pw_request_t *r, uwb_pw_req_a_msg_t *a, uwb_pw_req_b_msg_t *b) {
  if (r == NULL || a == NULL || b == NULL) return;
  const uwb_pw_hdr_t h = {0u, r->sender_id, r->dest_id, r->seq, r->gen, r->flags};
  memset(a, 0, sizeof *a);
  memset(b, 0, sizeof *b);
  a->h = h;
  a->h.kind = UWB_PW_KIND_REQ_A;
  b->h = h;
  b->h.kind = UWB_PW_KIND_REQ_B;
  a->x_m = (float)r->x_m;
  a->y_m = (float)r->y_m;
  a->pcol[0] = (float)r->pcol[0][0];
  a->pcol[1] = (float)(HALF * (r->pcol[0][1] + r->pcol[1][0]));
  a->pcol[2] = (float)r->pcol[1][1];
  for (int m = 2; m < N; m++) {
    a->pcol[3 + 2 * (m - 2)] = (float)r->pcol[m][0];
    a->pcol[4 + 2 * (m - 2)] = (float)r->pcol[m][1];
  }
  for (int k = 0; k < 2 * N; k++) a->sigma_r01[k] = (float)r->sigma[k];
  for (int k = 0; k < 4 * N; k++) b->sigma_r25[k] = (float)r->sigma[2 * N + k];
  b->omega = (float)r->omega;
}

int uwb_pw_request_from_wire(const uwb_pw_req_a_msg_t *a, const uwb_pw_req_b_msg_t *b, uwb_pw_request_t *out) {
  if (a == NULL || b == NULL || out == NULL) return UWB_PEER_MSG_ERR_ARG;
  /* REQ_B carries no gen/flags on the wire (uwb_peer_msg.h): they are REQ_A's. */
  if (a->h.sender_id != b->h.sender_id || a->h.dest_id != b->h.dest_id || a->h.seq != b->h.seq) {
    return UWB_PEER_MSG_ERR_FIELD;
  }
  out->sender_id = a->h.sender_id;
  out->dest_id = a->h.dest_id;
  out->seq = a->h.seq;
  out->gen = a->h.gen;
  out->flags = a->h.flags;
  out->x_m = (uwb_real)a->x_m;
  out->y_m = (uwb_real)a->y_m;
  out->pcol[0][0] = (uwb_real)a->pcol[0];
  out->pcol[0][1] = (uwb_real)a->pcol[1];
  out->pcol[1][0] = (uwb_real)a->pcol[1];
  out->pcol[1][1] = (uwb_real)a->pcol[2];
  for (int m = 2; m < N; m++) {
    out->pcol[m][0] = (uwb_real)a->pcol[3 + 2 * (m - 2)];
    out->pcol[m][1] = (uwb_real)a->pcol[4 + 2 * (m - 2)];
  }
  for (int k = 0; k < 2 * N; k++) out->sigma[k] = (uwb_real)a->sigma_r01[k];
  for (int k = 0; k < 4 * N; k++) out->sigma[2 * N + k] = (uwb_real)b->sigma_r25[k];
  out->omega = (uwb_real)b->omega;
  return 0;
}

void uwb_pw_report_to_wire(const uwb_pw_report_t *r, uwb_pw_report_msg_t *m) {
  if (r == NULL || m == NULL) return;
  memset(m, 0, sizeof *m);
  m->h.kind = UWB_PW_KIND_REPORT;
  m->h.sender_id = r->sender_id;
  m->h.dest_id = r->dest_id;
  m->h.seq = r->seq;
  m->h.gen = r->gen;
  m->h.flags = r->flags;
  m->range_m = (float)r->range_m;
  m->x_m = (float)r->x_m;
  m->y_m = (float)r->y_m;
  m->pxx_m2 = (float)r->pxx_m2;
  m->pxy_m2 = (float)r->pxy_m2;
  m->pyy_m2 = (float)r->pyy_m2;
  m->omega = (float)r->omega;
  for (int k = 0; k < N; k++) {
    m->sigma_r01[k] = (float)r->sigma_pos[0][k];
    m->sigma_r01[N + k] = (float)r->sigma_pos[1][k];
  }
}

void uwb_pw_report_from_wire(const uwb_pw_report_msg_t *m, uwb_pw_report_t *out) {
  if (m == NULL || out == NULL) return;
  out->sender_id = m->h.sender_id;
  out->dest_id = m->h.dest_id;
  out->seq = m->h.seq;
  out->gen = m->h.gen;
  out->flags = m->h.flags;
  out->range_m = (uwb_real)m->range_m;
  out->x_m = (uwb_real)m->x_m;
  out->y_m = (uwb_real)m->y_m;
  out->pxx_m2 = (uwb_real)m->pxx_m2;
  out->pxy_m2 = (uwb_real)m->pxy_m2;
  out->pyy_m2 = (uwb_real)m->pyy_m2;
  out->omega = (uwb_real)m->omega;
  for (int k = 0; k < N; k++) {
    out->sigma_pos[0][k] = (uwb_real)m->sigma_r01[k];
    out->sigma_pos[1][k] = (uwb_real)m->sigma_r01[N + k];
  }
}

const char *uwb_pw_status_name(uwb_pw_status_t st) {
  switch (st) {
    case UWB_PW_OK: return "ok";
    case UWB_PW_REFUSED: return "refused";
    case UWB_PW_NAK: return "nak";
    case UWB_PW_SKIP_COINCIDENT: return "skip_coincident";
    case UWB_PW_SKIP_NONFINITE: return "skip_nonfinite";
    case UWB_PW_BUSY: return "busy";
    case UWB_PW_STALE: return "stale";
    case UWB_PW_BAD_ARG: return "bad_arg";
  }
  return "unknown";
}
