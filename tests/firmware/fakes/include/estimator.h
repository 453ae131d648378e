/* Host fake of upstream's estimator queue API (same names). */
#ifndef FAKE_ESTIMATOR_H
#define FAKE_ESTIMATOR_H
#include "stabilizer_types.h"
#ifdef __cplusplus
extern "C" {
#endif
typedef enum { StateEstimatorTypeAutoSelect = 0, StateEstimatorTypeComplementary, StateEstimatorTypeKalman } StateEstimatorType;
typedef enum { MeasurementTypeTDOA, MeasurementTypePosition, MeasurementTypePose, MeasurementTypeDistance } MeasurementType;
typedef struct {
  MeasurementType type;
  union {
    distanceMeasurement_t distance;
  } data;
} measurement_t;
void estimatorEnqueue(const measurement_t *measurement);
static inline void estimatorEnqueueDistance(const distanceMeasurement_t *distance) {
  measurement_t m;
  m.type = MeasurementTypeDistance;
  m.data.distance = *distance;
  estimatorEnqueue(&m);
}
#ifdef __cplusplus
}
#endif
#endif
