/* Host fake of upstream's deck driver declaration API (same names and bit values). */
#ifndef FAKE_DECK_CORE_H
#define FAKE_DECK_CORE_H
#include <stdbool.h>
#include <stdint.h>
#include "estimator.h"
#define DECK_USING_PC11 (1 << 0)
#define DECK_USING_PC10 (1 << 1)
#define DECK_USING_PB7 (1 << 2)
#define DECK_USING_PB6 (1 << 3)
#define DECK_USING_IO_1 (1 << 4)
#define DECK_USING_IO_2 (1 << 5)
#define DECK_USING_IO_3 (1 << 6)
#define DECK_USING_IO_4 (1 << 7)
#define DECK_USING_PA2 (1 << 8)
#define DECK_USING_PA3 (1 << 9)
#define DECK_USING_PA5 (1 << 10)
#define DECK_USING_PA6 (1 << 11)
#define DECK_USING_PA7 (1 << 12)
#define DECK_USING_UART1 (DECK_USING_PC10 | DECK_USING_PC11)
#define DECK_USING_UART2 (DECK_USING_PA2 | DECK_USING_PA3)
#define DECK_USING_SPI (DECK_USING_PA5 | DECK_USING_PA6 | DECK_USING_PA7)
#define DECK_USING_I2C (DECK_USING_PB6 | DECK_USING_PB7)
#ifdef __cplusplus
extern "C" {
#endif
struct deckInfo_s;
typedef struct deck_driver {
  uint8_t vid;
  uint8_t pid;
  char *name;
  uint32_t usedPeriph;
  uint32_t usedGpio;
  StateEstimatorType requiredEstimator;
  bool requiredLowInterferenceRadioMode;
  bool requiredKalmanEstimatorAttitudeReversionOff;
  const void *memoryDef;
  const void *memoryDefSecondary;
  void (*init)(struct deckInfo_s *);
  bool (*test)(void);
  uint8_t (*status)(void);
} DeckDriver;
typedef struct deckInfo_s {
  uint8_t vid, pid;
  const DeckDriver *driver;
  char *productName;
} DeckInfo;
void fakeDeckRegisterDriver(const DeckDriver *d);
const DeckDriver *deckFindDriverByName(char *name);
#ifdef __cplusplus
}
#endif
/* Upstream places a pointer in a linker section; the fake registers at load time. */
#define DECK_DRIVER(NAME)                                                              \
  __attribute__((constructor)) static void fake_register_driver_##NAME(void) {        \
    fakeDeckRegisterDriver(&(NAME));                                                   \
  }
#endif
