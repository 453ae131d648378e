#ifndef FAKE_DECK_H
#define FAKE_DECK_H
#include "deck_core.h"
#include "deck_constants.h"
#include "deck_digital.h"
#include "deck_spi.h"
#endif
