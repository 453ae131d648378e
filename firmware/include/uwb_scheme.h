/* Inter-agent ranging schemes (SPEC.md §5), shared by the simulator and the
 * Crazyflie firmware. Plain C11: no OS or hardware includes, no globals; every
 * function is pure and all state is passed in. */
#ifndef UWB_SCHEME_H
#define UWB_SCHEME_H

#include "uwb_real.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  UWB_SCHEME_OFF = 0,    /* peer ranges are not applied */
  UWB_SCHEME_SIMPLE = 1, /* R = sigma^2 */
  UWB_SCHEME_CU = 2,     /* R = sigma^2 + S(P_j) */
  UWB_SCHEME_CICU = 3    /* 1-D covariance intersection of measured and predicted range */
} uwb_scheme_t;

#define UWB_SCHEME_COUNT 4

/* 2-D position estimate and its 2x2 covariance [[pxx, pxy], [pxy, pyy]]. */
typedef struct {
  uwb_real x_m, y_m;
  uwb_real pxx_m2, pxy_m2, pyy_m2;
} uwb_pos_estimate_t;

/* What the EKF's TWR update gets: measurement value z and its variance R. */
typedef struct {
  uwb_real z_m;
  uwb_real r_m2;
} uwb_range_meas_t;

typedef enum {
  UWB_SCHEME_OK = 0,
  UWB_SCHEME_SKIP_COINCIDENT = 1, /* |x_i - x_j| < UWB_SCHEME_COINCIDENT_EPS_M: u and the EKF's H are undefined */
  UWB_SCHEME_SKIP_NONFINITE = 2,  /* a NaN/Inf input, or a result that over/underflowed */
  UWB_SCHEME_SKIP_OFF = 3,        /* scheme is UWB_SCHEME_OFF */
  UWB_SCHEME_SKIP_BAD_ARG = 4     /* NULL pointer, unknown scheme, sigma <= 0 or range < 0 */
} uwb_scheme_status_t;

/* Below this distance between the two position estimates the ranging
 * direction u is undefined (0.1 mm: far below UWB noise, far above float
 * rounding at room scale). */
#define UWB_SCHEME_COINCIDENT_EPS_M ((uwb_real)1e-4)

/* S(P) = u^T P u for P = [[pxx, pxy], [pxy, pyy]] and a unit vector u.
 * Not clamped: a non-PSD P may give a negative value (see uwb_scheme_range_meas). */
uwb_real uwb_directional_variance(uwb_real pxx, uwb_real pxy, uwb_real pyy, uwb_real ux, uwb_real uy);

/* Turn one range measured by agent i ("self") to peer j into the (z, R) the
 * EKF's TWR update applies (SPEC §5).
 *  - Checks, in this order: out/self/peer NULL or unknown scheme -> SKIP_BAD_ARG;
 *    scheme OFF -> SKIP_OFF; a NaN/Inf among the inputs the scheme uses
 *    (range, sigma, both positions; covariances only for CU / CI-CU) ->
 *    SKIP_NONFINITE; sigma <= 0 or range < 0 -> SKIP_BAD_ARG; estimates closer
 *    than UWB_SCHEME_COINCIDENT_EPS_M -> SKIP_COINCIDENT (for every scheme,
 *    since the EKF's H = u is undefined there).
 *  - A non-PSD covariance (S(P) < 0 in the ranging direction) is treated as
 *    S(P) = 0: the peer then adds no uncertainty, it never removes any.
 *  - On OK, out->z_m >= 0 and out->r_m2 > 0 are finite; if the arithmetic
 *    overflows (absurd covariances) the result is SKIP_NONFINITE instead.
 *  - On any status other than OK, *out is left unchanged. */
uwb_scheme_status_t uwb_scheme_range_meas(uwb_scheme_t scheme, uwb_real range_m, uwb_real sigma_twr_m,
                                          const uwb_pos_estimate_t *self, const uwb_pos_estimate_t *peer,
                                          uwb_range_meas_t *out);

/* Split covariance intersection of a filter with one peer range (scheme "ci"
 * of the simulator, docs/ranging.md; Julier & Uhlmann 2001, Li & Nashashibi
 * 2013). The range's error has a fresh part, the TWR noise of variance
 * var_fresh (independent of both estimates), and a part of unknown
 * correlation with the filter's error, the peer's S(P_j) = var_peer; the
 * filter's whole error is treated as of unknown correlation. For any
 * 0 < omega <= 1 the fused information
 *   P+^-1 = omega P^-1 + h h^T / (var_fresh + var_peer / (1 - omega))
 * bounds the true error covariance whatever the correlation (omega = 1 only
 * when var_peer = 0: the plain Kalman update). In Kalman form: the update of P
 * with variance r = omega (var_fresh + var_peer / (1 - omega)), then
 * P <- P / omega. Returns the omega that minimises the determinant of the
 * whole posterior covariance (Julier & Uhlmann's choice: it does not depend on
 * the states' units), with r(omega) = var_fresh + var_peer / (1 - omega):
 *   log det(P+) / det(P) = -(n - 1) log omega + log r - log(s + omega r),
 * from the filter's n states and s = h^T P h (the range's variance seen by the
 * filter); 0 (do not fuse) when no omega makes it negative or an input is not
 * finite (n >= 1, s > 0, var_fresh > 0, var_peer >= 0); 1 when var_peer = 0.
 * Golden-section search over (0, 1), a fixed 48 steps. */
uwb_real uwb_ci_omega(int n_states, uwb_real s_m2, uwb_real var_fresh_m2, uwb_real var_peer_m2);

/* The range's noise for split covariance intersection, shared by the simulator (mm_twr_ci) and deck B
 * (uwb_range_step_ci): r_m2 in is CU's, var_fresh + var_peer (the peer's part, r_m2 - var_fresh, of
 * unknown correlation; clamped at 0); omega = uwb_ci_omega(n_states, s_m2, var_fresh, var_peer), and
 * r_m2 out = omega (var_fresh + var_peer / (1 - omega)), the Kalman form of
 * P+^-1 = omega P^-1 + h h^T / (var_fresh + var_peer / (1 - omega)); the caller then scales P by
 * 1 / omega. Returns omega; 0 (do not fuse, r_m2 untouched) as uwb_ci_omega. */
uwb_real uwb_ci_range_var(int n_states, uwb_real s_m2, uwb_real var_fresh_m2, uwb_real *r_m2);

/* "off", "simple", "cu", "cicu"; "unknown" for values outside the enum. */
const char *uwb_scheme_name(uwb_scheme_t s);

/* Inverse of uwb_scheme_name (exact, lower case). 0 ok, -1 unknown or NULL. */
int uwb_scheme_from_name(const char *name, uwb_scheme_t *out);

/* Short text for a status, for logs and error messages. */
const char *uwb_scheme_status_name(uwb_scheme_status_t st);

#ifdef __cplusplus
}
#endif

#endif /* UWB_SCHEME_H */
