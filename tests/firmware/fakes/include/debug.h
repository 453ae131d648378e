#ifndef FAKE_DEBUG_H
#define FAKE_DEBUG_H
#ifdef __cplusplus
extern "C" {
#endif
void fakeDebugPrint(const char *fmt, ...);
#ifdef __cplusplus
}
#endif
#define DEBUG_PRINT(fmt, ...) fakeDebugPrint(fmt, ##__VA_ARGS__)
#endif
