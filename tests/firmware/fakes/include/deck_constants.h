/* Host fake of upstream's deck pin API; ids match upstream's deckGPIOMapping order. */
#ifndef FAKE_DECK_CONSTANTS_H
#define FAKE_DECK_CONSTANTS_H
#include <stdbool.h>
#include <stdint.h>
#include "stm32fxxx.h"
#define LOW 0x0
#define HIGH 0x1
#define INPUT 0x0
#define OUTPUT 0x1
#define INPUT_PULLUP 0x2
#define INPUT_PULLDOWN 0x3
typedef struct { uint8_t id; } deckPin_t;
#ifdef __cplusplus
extern "C" {
#endif
extern const deckPin_t DECK_GPIO_RX1, DECK_GPIO_TX1, DECK_GPIO_SDA, DECK_GPIO_SCL, DECK_GPIO_IO1, DECK_GPIO_IO2,
    DECK_GPIO_IO3, DECK_GPIO_IO4, DECK_GPIO_TX2, DECK_GPIO_RX2, DECK_GPIO_SCK, DECK_GPIO_MISO, DECK_GPIO_MOSI;
#ifdef __cplusplus
}
#endif
#define FAKE_DECK_PIN_COUNT 13
#endif
