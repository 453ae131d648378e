#ifndef FAKE_KALMAN_H
#define FAKE_KALMAN_H
#ifdef __cplusplus
extern "C" {
#endif
typedef struct {
  float x, y, z;
  float pxx, pxy, pyy;
} fake_kalman_state_t;
extern fake_kalman_state_t fakeKalman;
#ifdef __cplusplus
}
#endif
#endif
