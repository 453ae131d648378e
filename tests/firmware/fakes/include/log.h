/* Host fake of upstream's log declaration macros and variable lookup API. */
#ifndef FAKE_LOG_H
#define FAKE_LOG_H
#include <stdbool.h>
#include <stdint.h>
#define LOG_UINT8 1
#define LOG_UINT16 2
#define LOG_UINT32 3
#define LOG_INT8 4
#define LOG_INT16 5
#define LOG_INT32 6
#define LOG_FLOAT 7
#define LOG_FP16 8
#define LOG_CORE 0x20
#define LOG_GROUP 0x80
#define LOG_START 1
#define LOG_STOP 0
#ifdef __cplusplus
extern "C" {
#endif
typedef uint16_t logVarId_t;
struct log_s {
  uint8_t type;
  char *name;
  void *address;
};
logVarId_t logGetVarId(const char *group, const char *name);
static inline bool logVarIdIsValid(logVarId_t varId) { return varId != 0xffffu; }
float logGetFloat(logVarId_t varid);
unsigned int logGetUint(logVarId_t varid);
void fakeLogRegisterGroup(const struct log_s *group);
#ifdef __cplusplus
}
#endif
#define LOG_ADD(TYPE, NAME, ADDRESS) {.type = (TYPE), .name = #NAME, .address = (void *)(ADDRESS)},
#define LOG_ADD_CORE(TYPE, NAME, ADDRESS) LOG_ADD(TYPE | LOG_CORE, NAME, ADDRESS)
#define LOG_ADD_GROUP(TYPE, NAME, ADDRESS) LOG_ADD(TYPE, NAME, ADDRESS)
#define LOG_GROUP_START(NAME) \
  static const struct log_s __logs_##NAME[] = { LOG_ADD_GROUP(LOG_GROUP | LOG_START, NAME, 0x0)
#define LOG_GROUP_STOP(NAME)                                                  \
  LOG_ADD_GROUP(LOG_GROUP | LOG_STOP, stop_##NAME, 0x0)                      \
  };                                                                         \
  __attribute__((constructor)) static void fake_log_register_##NAME(void) { \
    fakeLogRegisterGroup(__logs_##NAME);                                     \
  }
#endif
