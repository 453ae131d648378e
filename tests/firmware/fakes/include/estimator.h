/* Host fake of upstream's estimator queue API (same names). */
#ifndef FAKE_ESTIMATOR_H
#define FAKE_ESTIMATOR_H
#include <stdbool.h>
#include "stabilizer_types.h"
#ifdef __cplusplus
extern "C" {
#endif
typedef enum { StateEstimatorTypeAutoSelect = 0, StateEstimatorTypeComplementary, StateEstimatorTypeKalman } StateEstimatorType;
/* As firmware/patches makes upstream's (FAKE_ESTIMATOR_UNPATCHED: upstream's own). */
typedef enum {
  MeasurementTypeTDOA,
  MeasurementTypePosition,
  MeasurementTypePose,
  MeasurementTypeDistance,
  MeasurementTypeDistanceRelative, /* anchor relative to the state when applied */
  MeasurementTypeDistanceScaled    /* a distance, then P <- covScale P (scheme ci) */
} MeasurementType;
#ifndef FAKE_ESTIMATOR_UNPATCHED
#define ESTIMATOR_HAS_DISTANCE_RELATIVE 1
#define ESTIMATOR_HAS_DISTANCE_SCALED 1
#endif
typedef struct {
  distanceMeasurement_t distance;
  float covScale;
} distanceScaledMeasurement_t;
typedef struct {
  MeasurementType type;
  union {
    distanceMeasurement_t distance;
    distanceScaledMeasurement_t distanceScaled;
  } data;
} measurement_t;
bool estimatorEnqueue(const measurement_t *measurement); /* false: dropped (queue full) */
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
