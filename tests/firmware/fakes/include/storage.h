/* Stand-in for crazyflie-firmware's src/hal/interface/storage.h: the
 * key-value store in the EEPROM that persistent parameters use. Host fake:
 * Platform::storage (survives uwbDeckBHostPowerOn, cleared by Reset). */
#pragma once

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

bool storageStore(const char *key, const void *buffer, size_t length);
size_t storageFetch(const char *key, void *buffer, size_t length);

#ifdef __cplusplus
}
#endif
