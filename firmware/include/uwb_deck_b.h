/* Deck B: a second Loco Positioning deck (DW1000) running peer DS-TWR on its
 * own UWB channel, next to upstream's Loco deck (deck A, TDoA3) and the Flow
 * deck v2. Pins and identity are documented in firmware/README.md. */
#ifndef UWB_DECK_B_H
#define UWB_DECK_B_H

#include <stdbool.h>
#include <stdint.h>

#include "uwb_peer_twr.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Deck-B wiring (rewired deck, see README). IO1 (deck A CS), IO3 (Flow CS),
 * RX1/TX1 (deck A IRQ/RESET) and I2C are taken; SPI is a shared bus. */
#define UWB_DECK_B_CS_PIN DECK_GPIO_IO2
#define UWB_DECK_B_IRQ_PIN DECK_GPIO_IO4 /* PC12 -> EXTI line 12 */
#ifndef UWB_DECK_B_NO_RESET_PIN
#define UWB_DECK_B_RESET_PIN DECK_GPIO_TX2 /* PA2, UART2 TX: UART2 is lost to other decks */
#define UWB_DECK_B_USED_GPIO (DECK_USING_IO_2 | DECK_USING_IO_4 | DECK_USING_PA2)
#else
/* RSTn left unconnected: libdw1000 soft-resets the chip over SPI instead. */
#define UWB_DECK_B_USED_GPIO (DECK_USING_IO_2 | DECK_USING_IO_4)
#endif

/* Deck A (upstream Loco) uses channel 2, preamble code 9. */
#ifndef UWB_DECK_B_CHANNEL
#define UWB_DECK_B_CHANNEL CHANNEL_5
#define UWB_DECK_B_PREAMBLE_CODE PREAMBLE_CODE_64MHZ_10
#endif

/* Name the deck's 1-wire memory (or CONFIG_DECK_FORCE) must carry. */
#define UWB_DECK_B_NAME "uwbPeerB"

/* Covariance source reported in log uwbB.covSrc. */
enum { UWB_COV_SRC_NONE = 0, UWB_COV_SRC_DIAG_ONLY = 1, UWB_COV_SRC_FULL = 2 };

/* One iteration of the deck task: refresh params, wait for the IRQ or the
 * next protocol deadline, service it. The task loops on this; host tests call
 * it directly. */
void uwbDeckBTaskStep(void);

/* The driver's protocol instance and radio (read-only use: tests, debugging). */
const uwb_peer_twr_t *uwbDeckBEngine(void);
dwDevice_t *uwbDeckBDevice(void);
bool uwbDeckBIsInit(void);

#ifdef __cplusplus
}
#endif

#endif /* UWB_DECK_B_H */
