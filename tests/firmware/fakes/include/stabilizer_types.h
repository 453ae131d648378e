/* Host fake: the upstream stabilizer types the firmware code uses (same layout). */
#ifndef FAKE_STABILIZER_TYPES_H
#define FAKE_STABILIZER_TYPES_H
#include <stdint.h>
struct vec3_s {
  uint32_t timestamp;
  float x;
  float y;
  float z;
};
typedef struct vec3_s point_t;
typedef struct distanceMeasurement_s {
  union {
    struct {
      float x;
      float y;
      float z;
    };
    float pos[3];
  };
  uint8_t anchorId;
  float distance;
  float stdDev;
} distanceMeasurement_t;
#endif
