#ifndef FAKE_USEC_TIME_H
#define FAKE_USEC_TIME_H
#include <stdint.h>
#ifdef __cplusplus
extern "C" {
#endif
uint64_t usecTimestamp(void);
#ifdef __cplusplus
}
#endif
#endif
