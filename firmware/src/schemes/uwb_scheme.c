/* Inter-agent ranging schemes, SPEC.md §5. Each formula line cites the
 * SPEC bullet it implements. */
#include "uwb_scheme.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#ifdef UWB_REAL_IS_FLOAT
#define UWB_SQRT(x) sqrtf(x)
#define UWB_FABS(x) fabsf(x)
#else
#define UWB_SQRT(x) sqrt(x)
#define UWB_FABS(x) fabs(x)
#endif

#define UWB_ZERO ((uwb_real)0)
#define UWB_ONE ((uwb_real)1)
#define UWB_TWO ((uwb_real)2)

uwb_real uwb_directional_variance(uwb_real pxx, uwb_real pxy, uwb_real pyy, uwb_real ux, uwb_real uy) {
  /* §5: S(P) = u^T P u = Sxx cos^2 + 2 Sxy cos sin + Syy sin^2 */
  return pxx * ux * ux + UWB_TWO * pxy * ux * uy + pyy * uy * uy;
}

/* S(P) with the non-PSD convention of uwb_scheme_range_meas: never negative. */
static uwb_real directional_variance_clamped(const uwb_pos_estimate_t *p, uwb_real ux, uwb_real uy) {
  const uwb_real s = uwb_directional_variance(p->pxx_m2, p->pxy_m2, p->pyy_m2, ux, uy);
  return s > UWB_ZERO ? s : UWB_ZERO;
}

static int pos_finite(const uwb_pos_estimate_t *p) { return isfinite(p->x_m) && isfinite(p->y_m); }

static int cov_finite(const uwb_pos_estimate_t *p) {
  return isfinite(p->pxx_m2) && isfinite(p->pxy_m2) && isfinite(p->pyy_m2);
}

uwb_scheme_status_t uwb_scheme_range_meas(uwb_scheme_t scheme, uwb_real range_m, uwb_real sigma_twr_m,
                                          const uwb_pos_estimate_t *self, const uwb_pos_estimate_t *peer,
                                          uwb_range_meas_t *out) {
  if (out == NULL || self == NULL || peer == NULL) return UWB_SCHEME_SKIP_BAD_ARG;
  if (scheme != UWB_SCHEME_OFF && scheme != UWB_SCHEME_SIMPLE && scheme != UWB_SCHEME_CU &&
      scheme != UWB_SCHEME_CICU) {
    return UWB_SCHEME_SKIP_BAD_ARG;
  }
  if (scheme == UWB_SCHEME_OFF) return UWB_SCHEME_SKIP_OFF;

  const int uses_cov = scheme != UWB_SCHEME_SIMPLE;
  if (!isfinite(range_m) || !isfinite(sigma_twr_m) || !pos_finite(self) || !pos_finite(peer)) {
    return UWB_SCHEME_SKIP_NONFINITE;
  }
  if (uses_cov && (!cov_finite(peer) || (scheme == UWB_SCHEME_CICU && !cov_finite(self)))) {
    return UWB_SCHEME_SKIP_NONFINITE;
  }
  if (!(sigma_twr_m > UWB_ZERO) || range_m < UWB_ZERO) return UWB_SCHEME_SKIP_BAD_ARG;

  /* §5: u = (x_i - x_j) / |x_i - x_j|, between the estimates */
  const uwb_real dx = self->x_m - peer->x_m;
  const uwb_real dy = self->y_m - peer->y_m;
  const uwb_real d_est_m = UWB_SQRT(dx * dx + dy * dy);
  if (!isfinite(d_est_m)) return UWB_SCHEME_SKIP_NONFINITE;
  if (d_est_m < UWB_SCHEME_COINCIDENT_EPS_M) return UWB_SCHEME_SKIP_COINCIDENT;
  const uwb_real ux = dx / d_est_m;
  const uwb_real uy = dy / d_est_m;

  const uwb_real var_twr_m2 = sigma_twr_m * sigma_twr_m;
  uwb_real z_m = range_m;
  uwb_real r_m2 = var_twr_m2;

  switch (scheme) {
    case UWB_SCHEME_SIMPLE:
      /* §5 simple: R = sigma_twr^2 */
      break;
    case UWB_SCHEME_CU:
      /* §5 CU: R = sigma_twr^2 + S(P_j) */
      r_m2 = var_twr_m2 + directional_variance_clamped(peer, ux, uy);
      break;
    case UWB_SCHEME_CICU: {
      const uwb_real s_j_m2 = directional_variance_clamped(peer, ux, uy);
      const uwb_real s_i_m2 = directional_variance_clamped(self, ux, uy);
      /* §5 CI-CU estimate 1: d1 = d, sigma1^2 = sigma_twr^2 + S(P_j) */
      const uwb_real d1_m = range_m;
      const uwb_real var1_m2 = var_twr_m2 + s_j_m2;
      /* §5 CI-CU estimate 2: d2 = |x_i - x_j|, sigma2^2 = sigma_twr^2 + S(P_i) + S(P_j) */
      const uwb_real d2_m = d_est_m;
      const uwb_real var2_m2 = var_twr_m2 + s_i_m2 + s_j_m2;
      /* §5: informations a1 = 1/sigma1^2, a2 = 1/sigma2^2 */
      const uwb_real a1 = UWB_ONE / var1_m2;
      const uwb_real a2 = UWB_ONE / var2_m2;
      /* §5 fast CI: omega = (|a1+a2| - |a2| + |a1|) / (2 |a1+a2|) */
      const uwb_real sum_abs = UWB_FABS(a1 + a2);
      const uwb_real omega = (sum_abs - UWB_FABS(a2) + UWB_FABS(a1)) / (UWB_TWO * sum_abs);
      /* §5: a_CI = omega a1 + (1 - omega) a2 */
      const uwb_real a_ci = omega * a1 + (UWB_ONE - omega) * a2;
      /* §5: d_CI = (omega a1 d1 + (1 - omega) a2 d2) / a_CI */
      z_m = (omega * a1 * d1_m + (UWB_ONE - omega) * a2 * d2_m) / a_ci;
      /* §5: the EKF applies z = d_CI, R = 1 / a_CI */
      r_m2 = UWB_ONE / a_ci;
      break;
    }
    default:
      return UWB_SCHEME_SKIP_BAD_ARG;
  }

  /* Overflow of absurd covariances must never reach the filter as NaN/Inf. */
  if (!isfinite(z_m) || !isfinite(r_m2) || !(r_m2 > UWB_ZERO)) return UWB_SCHEME_SKIP_NONFINITE;
  out->z_m = z_m;
  out->r_m2 = r_m2;
  return UWB_SCHEME_OK;
}

#ifdef UWB_REAL_IS_FLOAT
#define UWB_LOG(x) logf(x)
#else
#define UWB_LOG(x) log(x)
#endif

/* log det(P+) / det(P) of uwb_ci_omega at omega. */
static uwb_real ci_log_det_ratio(uwb_real n1, uwb_real s, uwb_real vf, uwb_real vp, uwb_real w) {
  const uwb_real r = vf + vp / (UWB_ONE - w);
  return -n1 * UWB_LOG(w) + UWB_LOG(r) - UWB_LOG(s + w * r);
}

uwb_real uwb_ci_omega(int n_states, uwb_real s_m2, uwb_real var_fresh_m2, uwb_real var_peer_m2) {
  const uwb_real s = s_m2, vf = var_fresh_m2, vp = var_peer_m2;
  if (n_states < 1 || !isfinite(s) || !isfinite(vf) || !isfinite(vp)) return UWB_ZERO;
  if (!(s > UWB_ZERO) || !(vf > UWB_ZERO) || vp < UWB_ZERO) return UWB_ZERO;
  if (vp == UWB_ZERO) return UWB_ONE; /* a known peer: the Kalman update, which always shrinks det P */
  const uwb_real n1 = (uwb_real)(n_states - 1);
  const uwb_real k = (uwb_real)0.6180339887498949; /* (sqrt 5 - 1) / 2 */
  uwb_real lo = (uwb_real)1e-6, hi = UWB_ONE - (uwb_real)1e-6;
  uwb_real a = hi - k * (hi - lo), b = lo + k * (hi - lo);
  uwb_real fa = ci_log_det_ratio(n1, s, vf, vp, a), fb = ci_log_det_ratio(n1, s, vf, vp, b);
  for (int i = 0; i < 48; ++i) {
    if (fa < fb) {
      hi = b;
      b = a;
      fb = fa;
      a = hi - k * (hi - lo);
      fa = ci_log_det_ratio(n1, s, vf, vp, a);
    } else {
      lo = a;
      a = b;
      fa = fb;
      b = lo + k * (hi - lo);
      fb = ci_log_det_ratio(n1, s, vf, vp, b);
    }
  }
  const uwb_real w = (lo + hi) / UWB_TWO;
  const uwb_real f = ci_log_det_ratio(n1, s, vf, vp, w);
  return (isfinite(f) && f < UWB_ZERO) ? w : UWB_ZERO;
}

uwb_real uwb_ci_range_var(int n_states, uwb_real s_m2, uwb_real var_fresh_m2, uwb_real *r_m2) {
  const uwb_real vp = *r_m2 > var_fresh_m2 ? *r_m2 - var_fresh_m2 : UWB_ZERO;
  const uwb_real w = uwb_ci_omega(n_states, s_m2, var_fresh_m2, vp);
  if (!(w > UWB_ZERO)) return UWB_ZERO;
  /* omega = 1 only when vp = 0: the Kalman update */
  *r_m2 = w * (var_fresh_m2 + (w < UWB_ONE ? vp / (UWB_ONE - w) : UWB_ZERO));
  return w;
}

static const char *const k_scheme_names[UWB_SCHEME_COUNT] = {"off", "simple", "cu", "cicu"};

const char *uwb_scheme_name(uwb_scheme_t s) {
  const int i = (int)s;
  return (i >= 0 && i < UWB_SCHEME_COUNT) ? k_scheme_names[i] : "unknown";
}

int uwb_scheme_from_name(const char *name, uwb_scheme_t *out) {
  if (name == NULL || out == NULL) return -1;
  for (int i = 0; i < UWB_SCHEME_COUNT; i++) {
    if (strcmp(name, k_scheme_names[i]) == 0) {
      *out = (uwb_scheme_t)i;
      return 0;
    }
  }
  return -1;
}

const char *uwb_scheme_status_name(uwb_scheme_status_t st) {
  switch (st) {
    case UWB_SCHEME_OK: return "ok";
    case UWB_SCHEME_SKIP_COINCIDENT: return "skip_coincident";
    case UWB_SCHEME_SKIP_NONFINITE: return "skip_nonfinite";
    case UWB_SCHEME_SKIP_OFF: return "skip_off";
    case UWB_SCHEME_SKIP_BAD_ARG: return "skip_bad_arg";
  }
  return "unknown";
}
