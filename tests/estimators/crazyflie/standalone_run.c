/* A standalone run of upstream's Kalman filter: the fixture's sources compiled on their own
 * (-O0) and driven by a plain C loop written from estimator_kalman.c (kalmanTask,
 * updateQueuedMeasurements with firmware/patches' MeasurementTypeDistanceRelative), reading one
 * command per line from stdin (floats as C99 hex, exact). `print` writes S and P in hex.
 * The host estimator (src/estimators/crazyflie/cf_filter.cpp) must give the same bits. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "axis3fSubSampler.h"
#include "kalman_core.h"
#include "kalman_core_params_defaults.h"
#include "kalman_supervisor.h"
#include "mm_distance.h"
#include "mm_flow.h"
#include "mm_tdoa.h"
#include "mm_tof.h"
#include "outlierFilterTdoa.h"
#include "physicalConstants.h"

static kalmanCoreParams_t params;
static kalmanCoreData_t core;
static OutlierFilterTdoaState_t outlier;
static Axis3fSubSampler_t accSub, gyroSub;
static Axis3f gyroLatest;
static unsigned nextPredictionMs;

static void init(unsigned nowMs) {
  axis3fSubSamplerInit(&accSub, GRAVITY_MAGNITUDE);
  axis3fSubSamplerInit(&gyroSub, DEG_TO_RAD);
  outlierFilterTdoaReset(&outlier);
  kalmanCoreInit(&core, &params, nowMs);
  nextPredictionMs = nowMs;
}

static int fail(int line, const char *what) {
  fprintf(stderr, "standalone_run: line %d: %s\n", line, what);
  return 2;
}

int main(void) {
  char buf[1024];
  int line = 0;
  while (fgets(buf, sizeof buf, stdin)) {
    ++line;
    char cmd[32];
    if (sscanf(buf, "%31s", cmd) != 1) continue;
    const char *rest = buf + strlen(cmd) + 1;
    float v[12];
    unsigned ms;
    if (!strcmp(cmd, "init")) {
      /* x y z vx vy sigma_xy sigma_v ms */
      if (sscanf(rest, "%a %a %a %a %a %a %a %u", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &ms) != 8)
        return fail(line, "init");
      kalmanCoreDefaultParams(&params);
      params.initialX = v[0];
      params.initialY = v[1];
      params.initialZ = v[2];
      params.stdDevInitialPosition_xy = v[5];
      params.stdDevInitialVelocity = v[6];
      init(ms);
      core.S[KC_STATE_PX] = v[3];
      core.S[KC_STATE_PY] = v[4];
    } else if (!strcmp(cmd, "imu")) {
      Axis3f acc, gyro;
      if (sscanf(rest, "%a %a %a %a %a %a", &acc.x, &acc.y, &acc.z, &gyro.x, &gyro.y, &gyro.z) != 6)
        return fail(line, "imu");
      axis3fSubSamplerAccumulate(&accSub, &acc);
      axis3fSubSamplerAccumulate(&gyroSub, &gyro);
      gyroLatest = gyro;
    } else if (!strcmp(cmd, "loop")) {
      /* kalmanTask up to updateQueuedMeasurements */
      if (sscanf(rest, "%u", &ms) != 1) return fail(line, "loop");
      if (ms >= nextPredictionMs) {
        axis3fSubSamplerFinalize(&accSub);
        axis3fSubSamplerFinalize(&gyroSub);
        kalmanCorePredict(&core, &params, &accSub.subSample, &gyroSub.subSample, ms, true);
        nextPredictionMs = ms + 10;
      }
      kalmanCoreAddProcessNoise(&core, &params, ms);
    } else if (!strcmp(cmd, "end")) {
      if (sscanf(rest, "%u", &ms) != 1) return fail(line, "end");
      kalmanCoreFinalize(&core);
      if (!kalmanSupervisorIsStateWithinBounds(&core)) init(ms);
    } else if (!strcmp(cmd, "tdoa")) {
      tdoaMeasurement_t t;
      memset(&t, 0, sizeof t);
      if (sscanf(rest, "%a %a %a %a %a %a %a %a %u", &t.anchorPositions[0].x, &t.anchorPositions[0].y,
                 &t.anchorPositions[0].z, &t.anchorPositions[1].x, &t.anchorPositions[1].y, &t.anchorPositions[1].z,
                 &t.distanceDiff, &t.stdDev, &ms) != 9)
        return fail(line, "tdoa");
      kalmanCoreUpdateWithTdoa(&core, &t, ms, &outlier);
    } else if (!strcmp(cmd, "dist") || !strcmp(cmd, "rel")) {
      distanceMeasurement_t d;
      memset(&d, 0, sizeof d);
      if (sscanf(rest, "%a %a %a %a %a", &d.x, &d.y, &d.z, &d.distance, &d.stdDev) != 5) return fail(line, "dist");
      if (!strcmp(cmd, "rel")) { /* the patched MeasurementTypeDistanceRelative case */
        d.x += core.S[KC_STATE_X];
        d.y += core.S[KC_STATE_Y];
        d.z += core.S[KC_STATE_Z];
      }
      kalmanCoreUpdateWithDistance(&core, &d);
    } else if (!strcmp(cmd, "tof")) {
      tofMeasurement_t t;
      memset(&t, 0, sizeof t);
      if (sscanf(rest, "%a %a", &t.distance, &t.stdDev) != 2) return fail(line, "tof");
      kalmanCoreUpdateWithTof(&core, &t);
    } else if (!strcmp(cmd, "flow")) {
      flowMeasurement_t f;
      memset(&f, 0, sizeof f);
      if (sscanf(rest, "%a %a %a %a %a", &f.dpixelx, &f.dpixely, &f.stdDevX, &f.stdDevY, &f.dt) != 5)
        return fail(line, "flow");
      kalmanCoreUpdateWithFlow(&core, &f, &gyroLatest);
    } else if (!strcmp(cmd, "print")) {
      for (int i = 0; i < KC_STATE_DIM; i++) printf("%a ", core.S[i]);
      for (int i = 0; i < KC_STATE_DIM; i++)
        for (int j = 0; j < KC_STATE_DIM; j++) printf("%a ", core.P[i][j]);
      for (int i = 0; i < 4; i++) printf("%a ", core.q[i]);
      printf("\n");
    } else {
      return fail(line, "unknown command");
    }
  }
  return 0;
}
