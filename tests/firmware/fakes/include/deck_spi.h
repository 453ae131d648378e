#ifndef FAKE_DECK_SPI_H
#define FAKE_DECK_SPI_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
/* Upstream maps these to SPI_BaudRatePrescaler_N; the values only need to differ. */
#define SPI_BAUDRATE_21MHZ 4
#define SPI_BAUDRATE_12MHZ 8
#define SPI_BAUDRATE_6MHZ 16
#define SPI_BAUDRATE_3MHZ 32
#define SPI_BAUDRATE_2MHZ 64
#ifdef __cplusplus
extern "C" {
#endif
void spiBegin(void);
void spiBeginTransaction(uint16_t baudRatePrescaler);
void spiEndTransaction(void);
bool spiExchange(size_t length, const uint8_t *data_tx, uint8_t *data_rx);
#ifdef __cplusplus
}
#endif
#endif
