/* SPI1 as a polled master, mode 0 (CPOL 0, CPHA 0: the DW1000's default, GPIO5/6 low),
 * 8-bit frames, MSB first, software chip select. */
#ifndef ANCHOR_SPI_H
#define ANCHOR_SPI_H

#include <stddef.h>
#include <stdint.h>

void spi_init(void);
/* The nearest APB2 / 2^k at or below max_hz (k = 1..8). */
void spi_set_max_hz(uint32_t max_hz);
/* Full duplex: tx may be NULL (sends zeros), rx may be NULL (discards). */
void spi_transfer(const uint8_t *tx, uint8_t *rx, size_t len);

#endif
