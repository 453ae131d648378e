#ifndef FAKE_DECK_DIGITAL_H
#define FAKE_DECK_DIGITAL_H
#include "deck_constants.h"
#ifdef __cplusplus
extern "C" {
#endif
void pinMode(const deckPin_t pin, const uint32_t mode);
void digitalWrite(const deckPin_t pin, const uint32_t val);
int digitalRead(const deckPin_t pin);
#ifdef __cplusplus
}
#endif
#endif
