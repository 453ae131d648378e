#include "cf_core.h"

#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "axis3fSubSampler.h"
#include "estimator.h" /* firmware/patches: MeasurementTypeDistanceRelative */
#include "kalman_core.h"
#include "kalman_supervisor.h"
#include "mm_distance.h"
#include "mm_flow.h"
#include "mm_tdoa.h"
#include "mm_tof.h"
#include "outlierFilterTdoa.h"
#include "physicalConstants.h"

#if !defined(ESTIMATOR_HAS_DISTANCE_RELATIVE) || !defined(ESTIMATOR_HAS_STATE_SCALAR) || !defined(ESTIMATOR_HAS_DISTANCE_SCALED)
#error "upstream's estimator.h without firmware/patches applied"
#endif

/* estimator_kalman.c: predictions every 10 ms; the drone is flying (supervisorIsFlying) all run,
 * unless built for general purpose (cf_agent_general_purpose). */
#define CF_PREDICTION_INTERVAL_MS 10u

struct cf_agent_s {
  kalmanCoreParams_t params;
  kalmanCoreData_t core;
  OutlierFilterTdoaState_t outlier;
  Axis3fSubSampler_t acc_sub, gyro_sub;
  Axis3f gyro_latest;
  uint32_t next_prediction_ms;
  int64_t resets;
  bool general_purpose;
};

cf_agent_t *cf_agent_new(void) { return (cf_agent_t *)calloc(1, sizeof(cf_agent_t)); }

void cf_agent_free(cf_agent_t *a) { free(a); }

/* estimatorKalmanInit: sub-samplers (g -> m/s^2, deg/s -> rad/s), outlier filter, core. */
static void cf_reset(cf_agent_t *a, uint32_t now_ms) {
  axis3fSubSamplerInit(&a->acc_sub, GRAVITY_MAGNITUDE);
  axis3fSubSamplerInit(&a->gyro_sub, DEG_TO_RAD);
  outlierFilterTdoaReset(&a->outlier);
  kalmanCoreInit(&a->core, &a->params, now_ms);
  a->next_prediction_ms = now_ms;
}

void cf_agent_init(cf_agent_t *a, float x_m, float y_m, float z_m, float vx_mps, float vy_mps, float sigma_xy_m,
                   float sigma_v_mps, uint32_t now_ms) {
  memset(a, 0, sizeof *a);
  kalmanCoreDefaultParams(&a->params);
  a->params.initialX = x_m;
  a->params.initialY = y_m;
  a->params.initialZ = z_m;
  a->params.stdDevInitialPosition_xy = sigma_xy_m;
  a->params.stdDevInitialVelocity = sigma_v_mps;
  cf_reset(a, now_ms);
  /* Upstream starts at rest; the simulator's agents start on their loop. */
  a->core.S[KC_STATE_PX] = vx_mps;
  a->core.S[KC_STATE_PY] = vy_mps;
}

void cf_agent_general_purpose(cf_agent_t *a) {
  /* estimator_kalman.c: quadIsFlying = false; kalman_core_params_defaults.h: procNoiseAcc_z = 0.5. */
  a->general_purpose = true;
  a->params.procNoiseAcc_z = 0.5f;
}

void cf_agent_imu(cf_agent_t *a, const Axis3f *acc_g, const Axis3f *gyro_dps) {
  axis3fSubSamplerAccumulate(&a->acc_sub, acc_g);
  axis3fSubSamplerAccumulate(&a->gyro_sub, gyro_dps);
  a->gyro_latest = *gyro_dps;
}

void cf_agent_loop_begin(cf_agent_t *a, uint32_t now_ms) {
  if (now_ms >= a->next_prediction_ms) {
    axis3fSubSamplerFinalize(&a->acc_sub);
    axis3fSubSamplerFinalize(&a->gyro_sub);
    kalmanCorePredict(&a->core, &a->params, &a->acc_sub.subSample, &a->gyro_sub.subSample, now_ms, !a->general_purpose);
    a->next_prediction_ms = now_ms + CF_PREDICTION_INTERVAL_MS;
  }
  kalmanCoreAddProcessNoise(&a->core, &a->params, now_ms);
}

void cf_agent_loop_end(cf_agent_t *a, uint32_t now_ms) {
  kalmanCoreFinalize(&a->core);
  if (!kalmanSupervisorIsStateWithinBounds(&a->core)) {
    cf_reset(a, now_ms);
    ++a->resets;
  }
}

int cf_agent_tdoa(cf_agent_t *a, const tdoaMeasurement_t *m, uint32_t now_ms) {
  tdoaMeasurement_t t = *m;
  /* Upstream does not say whether it applied the sample: an applied scalar update changes P. */
  float p_before[KC_STATE_DIM][KC_STATE_DIM];
  memcpy(p_before, a->core.P, sizeof p_before);
  kalmanCoreUpdateWithTdoa(&a->core, &t, now_ms, &a->outlier);
  return memcmp(p_before, a->core.P, sizeof p_before) != 0;
}

void cf_agent_distance(cf_agent_t *a, const distanceMeasurement_t *m) {
  distanceMeasurement_t d = *m;
  kalmanCoreUpdateWithDistance(&a->core, &d);
}

void cf_agent_distance_relative(cf_agent_t *a, const distanceMeasurement_t *m) {
  /* The patched updateQueuedMeasurements: anchor += state, then the distance update. */
  distanceMeasurement_t d = *m;
  d.x += a->core.S[KC_STATE_X];
  d.y += a->core.S[KC_STATE_Y];
  d.z += a->core.S[KC_STATE_Z];
  kalmanCoreUpdateWithDistance(&a->core, &d);
}

void cf_agent_state_scalar(cf_agent_t *a, const float h[9], float error, float std_dev) {
  /* The patched updateQueuedMeasurements: the queued row into kalmanCoreScalarUpdate. */
  stateScalarMeasurement_t m;
  memcpy(m.h, h, sizeof m.h);
  m.error = error;
  m.stdDev = std_dev;
  arm_matrix_instance_f32 H = {1, KC_STATE_DIM, m.h};
  kalmanCoreScalarUpdate(&a->core, &H, m.error, m.stdDev);
}

void cf_agent_distance_scaled(cf_agent_t *a, const distanceMeasurement_t *m, float cov_scale) {
  /* The patched updateQueuedMeasurements: the plain distance update, then P <- cov_scale P. */
  cf_agent_distance(a, m);
  kalmanCoreScaleCovariance(&a->core, cov_scale);
}

void cf_agent_tof(cf_agent_t *a, const tofMeasurement_t *m) {
  tofMeasurement_t t = *m;
  kalmanCoreUpdateWithTof(&a->core, &t);
}

void cf_agent_flow(cf_agent_t *a, const flowMeasurement_t *m) { kalmanCoreUpdateWithFlow(&a->core, m, &a->gyro_latest); }

void cf_agent_state(const cf_agent_t *a, float S[9], float P[81], float q[4], float R[9]) {
  if (S) memcpy(S, a->core.S, sizeof a->core.S);
  if (P) memcpy(P, a->core.P, sizeof a->core.P);
  if (q) memcpy(q, a->core.q, sizeof a->core.q);
  if (R) memcpy(R, a->core.R, sizeof a->core.R);
}

int64_t cf_agent_resets(const cf_agent_t *a) { return a->resets; }
