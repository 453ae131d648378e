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

/* Deck-B wiring, a build option (EXTRA_CFLAGS=-DUWB_DECK_B_PINOUT=...).
 * IO1 (deck A CS), IO3 (Flow CS), RX1/TX1 (deck A IRQ/RESET) and I2C are
 * taken; SPI is a shared bus. Both pinouts claim IO2, IO4 and TX2 (PA2).
 *  THESIS (default): the thesis's double-deck hardware, CS = IO4 (PC12),
 *    IRQ = IO2 (PB5, EXTI line 5), RESET = TX2. Default because it is the
 *    wiring that exists: on a thesis-wired deck the other pinout would drive
 *    IO2 against the DW1000's IRQ output.
 *  IO2_CS: CS = IO2 (PB5), IRQ = IO4 (PC12, EXTI line 12), RESET = TX2, the
 *    wiring this tree's README described before. */
#define UWB_DECK_B_PINOUT_THESIS 1
#define UWB_DECK_B_PINOUT_IO2_CS 2
#ifndef UWB_DECK_B_PINOUT
#define UWB_DECK_B_PINOUT UWB_DECK_B_PINOUT_THESIS
#endif

#if UWB_DECK_B_PINOUT == UWB_DECK_B_PINOUT_THESIS
#define UWB_DECK_B_CS_PIN DECK_GPIO_IO4
#define UWB_DECK_B_IRQ_PIN DECK_GPIO_IO2
#define UWB_DECK_B_IRQ_PORT_SOURCE EXTI_PortSourceGPIOB
#define UWB_DECK_B_IRQ_PIN_SOURCE EXTI_PinSource5
#define UWB_DECK_B_IRQ_EXTI_LINE EXTI_Line5
#define UWB_DECK_B_EXTI_CALLBACK EXTI5_Callback
#define UWB_DECK_B_PINOUT_NAME "CS IO4, IRQ IO2"
#elif UWB_DECK_B_PINOUT == UWB_DECK_B_PINOUT_IO2_CS
#define UWB_DECK_B_CS_PIN DECK_GPIO_IO2
#define UWB_DECK_B_IRQ_PIN DECK_GPIO_IO4
#define UWB_DECK_B_IRQ_PORT_SOURCE EXTI_PortSourceGPIOC
#define UWB_DECK_B_IRQ_PIN_SOURCE EXTI_PinSource12
#define UWB_DECK_B_IRQ_EXTI_LINE EXTI_Line12
#define UWB_DECK_B_EXTI_CALLBACK EXTI12_Callback
#define UWB_DECK_B_PINOUT_NAME "CS IO2, IRQ IO4"
#else
#error "UWB_DECK_B_PINOUT must be UWB_DECK_B_PINOUT_THESIS (1) or UWB_DECK_B_PINOUT_IO2_CS (2)"
#endif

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

/* uwbB.agentId / uwbB.nAgents until configured: deck B stays silent. */
#define UWB_DECK_B_UNSET 255u

/* The deck task services at most this many interrupts per wake-up; an IRQ
 * line still high after that (broken wire, chip stuck) is counted
 * (log uwbB.nIrqStuck) and left until the next tick. */
#define UWB_DECK_B_IRQ_MAX_LOOPS 8u
/* Health probe period (upstream's Loco deck probes after a quiet spell):
 * CHAN_CTRL must still read what was configured. */
#define UWB_DECK_B_HEALTH_PROBE_MS 500u

/* Covariance source reported in log uwbB.covSrc. */
enum { UWB_COV_SRC_NONE = 0, UWB_COV_SRC_DIAG_ONLY = 1, UWB_COV_SRC_FULL = 2 };

/* Deck health (log uwbB.health, deck status): 0 ok. */
enum {
  UWB_DECK_B_OK = 0,
  UWB_DECK_B_NOT_INIT = 1,     /* no DW1000 answered at init */
  UWB_DECK_B_SPI_DEAD = 2,     /* the chip stopped answering over SPI */
  UWB_DECK_B_CONFIG_LOST = 3,  /* CHAN_CTRL changed (chip reset): reconfiguring */
  UWB_DECK_B_UNCONFIGURED = 4, /* agentId / nAgents not set yet: silent */
  UWB_DECK_B_NO_KEY = 5         /* no swarm key provisioned since boot: silent */
};

/* The swarm key's app-channel packet (CRTP port 13, channel 2; cflib
 * Crazyflie.appchannel.send_packet), written by scripts/crazyflie/swarm_config.py:
 *   set:   'U' 'K' 0x01 key[16]     (19 bytes)
 *   clear: 'U' 'K' 0x02             (3 bytes)
 * reply: 'U' 'K' status (0 ok, 1 refused) keyId (u32 LE, uwb_auth_key_id; 0 none).
 * The key is never echoed, logged or readable as a parameter. */
#define UWB_DECK_B_KEY_PACKET_MAGIC0 0x55u /* 'U' */
#define UWB_DECK_B_KEY_PACKET_MAGIC1 0x4Bu /* 'K' */
#define UWB_DECK_B_KEY_PACKET_SET 0x01u
#define UWB_DECK_B_KEY_PACKET_CLEAR 0x02u
#define UWB_DECK_B_KEY_PACKET_BYTES 19u
#define UWB_DECK_B_KEY_REPLY_OK 0u
#define UWB_DECK_B_KEY_REPLY_BAD 1u
/* Storage key of the frame-counter reservation (u32 LE). */
#define UWB_DECK_B_CTR_KEY "uwbB.ctr"

/* One iteration of the deck task: refresh params, wait for the IRQ or the
 * next protocol deadline, service it. The task loops on this; host tests call
 * it directly. */
void uwbDeckBTaskStep(void);

/* The driver's protocol instance and radio (read-only use: tests, debugging). */
const uwb_peer_twr_t *uwbDeckBEngine(void);
dwDevice_t *uwbDeckBDevice(void);
bool uwbDeckBIsInit(void);
uint8_t uwbDeckBHealth(void);

#ifdef UWB_DECK_B_HOST_TEST
/* Host tests only: back to the state at power-on (parameters at their
 * defaults, not initialised), so each test boots its own deck. */
void uwbDeckBHostPowerOn(void);
#endif

#ifdef __cplusplus
}
#endif

#endif /* UWB_DECK_B_H */
