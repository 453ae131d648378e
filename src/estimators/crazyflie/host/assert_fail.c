/* Host stand-in for upstream's assertFail (src/utils/src/cfassert.c): on the
 * drone a failed ASSERT stores the location and resets the MCU; here it names
 * the location and aborts, so a broken invariant never yields numbers. */
#include <stdio.h>
#include <stdlib.h>

void assertFail(char *exp, char *file, int line);

void assertFail(char *exp, char *file, int line) {
  fprintf(stderr, "crazyflie kalman_core: assertion '%s' failed at %s:%d\n", exp, file, line);
  abort();
}
