#include "spi.h"

#include "board.h"
#include "stm32f401.h"

void spi_init(void)
{
	RCC_APB2ENR |= RCC_APB2ENR_SPI1EN;
	/* SSM + SSI: the NSS input is held high in software, we drive CS ourselves. */
	SPI1_CR1 = SPI_CR1_MSTR | SPI_CR1_SSM | SPI_CR1_SSI | (7u << SPI_CR1_BR_SHIFT);
	SPI1_CR1 |= SPI_CR1_SPE;
}

void spi_set_max_hz(uint32_t max_hz)
{
	uint32_t br = 0u;
	while (br < 7u && (BOARD_APB2_HZ >> (br + 1u)) > max_hz)
		br++;
	while (SPI1_SR & SPI_SR_BSY)
		;
	/* BR may only change while the peripheral is disabled (RM0368 20.5.1). */
	SPI1_CR1 &= ~SPI_CR1_SPE;
	SPI1_CR1 = (SPI1_CR1 & ~(7u << SPI_CR1_BR_SHIFT)) | (br << SPI_CR1_BR_SHIFT);
	SPI1_CR1 |= SPI_CR1_SPE;
}

void spi_transfer(const uint8_t *tx, uint8_t *rx, size_t len)
{
	for (size_t i = 0; i < len; i++) {
		while (!(SPI1_SR & SPI_SR_TXE))
			;
		SPI1_DR = tx != NULL ? tx[i] : 0u;
		while (!(SPI1_SR & SPI_SR_RXNE))
			;
		uint8_t b = (uint8_t)SPI1_DR;
		if (rx != NULL)
			rx[i] = b;
	}
	while (SPI1_SR & SPI_SR_BSY)
		;
}
