/* Host fake of upstream's estimator_kalman.h, including the function added by
 * firmware/patches/0001-kalman-expose-xy-position-covariance.patch. */
#ifndef FAKE_ESTIMATOR_KALMAN_H
#define FAKE_ESTIMATOR_KALMAN_H
#include "stabilizer_types.h"
#ifdef __cplusplus
extern "C" {
#endif
void estimatorKalmanGetEstimatedPos(point_t *pos);
void estimatorKalmanGetPositionCovXY(point_t *pos, float cov_m2[3]);
#ifdef __cplusplus
}
#endif
#endif
