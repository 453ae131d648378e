/* One Crazyflie's own estimator on the host (estimator=crazyflie, SPEC 4.1): upstream's
 * kalmanCoreData_t with the loop of its estimator task (estimator_kalman.c: kalmanTask and
 * updateQueuedMeasurements, with firmware/patches' MeasurementTypeDistanceRelative). In C because
 * upstream's headers are C only (they name parameters `this`). Upstream keeps its scratch
 * matrices in function-static buffers: the caller serialises every call (cf_filter.h). */
#ifndef UWBSIM_CF_CORE_H
#define UWBSIM_CF_CORE_H
#include <stdint.h>

#include "imu_types.h"
#include "stabilizer_types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cf_agent_s cf_agent_t;

cf_agent_t *cf_agent_new(void);
void cf_agent_free(cf_agent_t *a);

/* Upstream's default parameters (kalmanCoreDefaultParams) with the start: position (x, y, z), world
 * velocity (level start: body = world) and the xy position / velocity standard deviations. */
void cf_agent_init(cf_agent_t *a, float x_m, float y_m, float z_m, float vx_mps, float vy_mps, float sigma_xy_m,
                   float sigma_v_mps, uint32_t now_ms);
/* After cf_agent_init: the filter as built with CONFIG_ESTIMATOR_KALMAN_GENERAL_PURPOSE (a tracker, not a
 * quadrotor): quadIsFlying false (the whole accelerometer, attitude reversion), procNoiseAcc_z 0.5. */
void cf_agent_general_purpose(cf_agent_t *a);
/* The sensors task's push: accelerometer in g, gyroscope in deg/s, into the sub-samplers. */
void cf_agent_imu(cf_agent_t *a, const Axis3f *acc_g, const Axis3f *gyro_dps);
/* kalmanTask's loop at now_ms up to the measurements: the prediction when due (100 Hz), process noise. */
void cf_agent_loop_begin(cf_agent_t *a, uint32_t now_ms);
/* ... and after them: finalisation, the state supervisor (out of bounds: reset, as upstream; counted). */
void cf_agent_loop_end(cf_agent_t *a, uint32_t now_ms);

/* The queued measurements, as updateQueuedMeasurements applies them. */
/* cf_agent_tdoa returns 1 if the filter took it, 0 if upstream's outlier filter (or the geometry) refused it. */
int cf_agent_tdoa(cf_agent_t *a, const tdoaMeasurement_t *m, uint32_t now_ms);
void cf_agent_distance(cf_agent_t *a, const distanceMeasurement_t *m);
void cf_agent_distance_relative(cf_agent_t *a, const distanceMeasurement_t *m); /* anchor relative to the state */
/* MeasurementTypeStateScalar (firmware/patches): one scalar update with row h over the 9 states. */
void cf_agent_state_scalar(cf_agent_t *a, const float h[9], float error, float std_dev);
/* MeasurementTypeDistanceScaled (firmware/patches, scheme ci): the distance, then the whole P scaled by
 * cov_scale (kalmanCoreScaleCovariance: only a finite cov_scale > 1 scales). */
void cf_agent_distance_scaled(cf_agent_t *a, const distanceMeasurement_t *m, float cov_scale);
void cf_agent_tof(cf_agent_t *a, const tofMeasurement_t *m);
void cf_agent_flow(cf_agent_t *a, const flowMeasurement_t *m);

/* The filter's state S (9), covariance P (9 x 9 row-major), quaternion q (w, x, y, z), rotation R
 * (3 x 3 row-major, body to world); any pointer may be NULL. */
void cf_agent_state(const cf_agent_t *a, float S[9], float P[81], float q[4], float R[9]);
int64_t cf_agent_resets(const cf_agent_t *a);

#ifdef __cplusplus
}
#endif
#endif
