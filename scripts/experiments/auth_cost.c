/* Host timing of uwb_auth_open on a 125-byte frame (scripts/experiments/auth_cost.sh). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>

#include "uwb_auth.h"

int main(void) {
  uwb_auth_key_t key = {0x0706050403020100ull, 0x0f0e0d0c0b0a0908ull};
  uint8_t frame[125];
  for (unsigned i = 0; i < sizeof frame; i++) frame[i] = (uint8_t)i;
  if (uwb_auth_seal(&key, frame, 113, sizeof frame, 7u, 6u) != 125) return 1;
  const int reps = 200000;
  uint32_t ctr = 0, sink = 0;
  struct timespec a, b;
  clock_gettime(CLOCK_MONOTONIC, &a);
  for (int r = 0; r < reps; r++) {
    frame[0] ^= (uint8_t)(r & 1); /* half the frames forged: the check cannot be hoisted */
    sink += (uint32_t)uwb_auth_open(&key, frame, sizeof frame, 6u, &ctr);
  }
  clock_gettime(CLOCK_MONOTONIC, &b);
  const double ns = ((double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec)) / reps;
  printf("host: uwb_auth_open of a 125-byte frame %.0f ns (-O2; checksum %u)\n", ns, (unsigned)sink);
  return 0;
}
