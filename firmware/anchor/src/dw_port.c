#include "dw_port.h"

#include "board.h"
#include "clock.h"
#include "gpio.h"
#include "spi.h"

/* The DW1000 takes up to 3 MHz on its crystal clock and 20 MHz once its PLL runs. */
#define DW_SPI_SLOW_HZ 3000000u
#define DW_SPI_FAST_HZ 20000000u

static void dw_port_select(bool on)
{
	gpio_write(BOARD_DW_CS_PORT, BOARD_DW_CS_PIN, !on);
}

static int dw_port_read(void *user, const uint8_t *header, size_t hlen, uint8_t *data, size_t len)
{
	(void)user;
	dw_port_select(true);
	spi_transfer(header, NULL, hlen);
	spi_transfer(NULL, data, len);
	dw_port_select(false);
	return 0;
}

static int dw_port_write(void *user, const uint8_t *header, size_t hlen, const uint8_t *data,
			 size_t len)
{
	(void)user;
	dw_port_select(true);
	spi_transfer(header, NULL, hlen);
	spi_transfer(data, NULL, len);
	dw_port_select(false);
	return 0;
}

static void dw_port_set_speed(void *user, enum dw1000_spi_speed speed)
{
	(void)user;
	spi_set_max_hz(speed == DW1000_SPI_FAST ? DW_SPI_FAST_HZ : DW_SPI_SLOW_HZ);
}

static void dw_port_reset(void *user)
{
	(void)user;
	board_dw_reset_pulse();
}

static void dw_port_delay_us(void *user, uint32_t us)
{
	(void)user;
	clock_delay_us(us);
}

static const struct dw1000_spi_ops dw_port_ops_table = {
	.read = dw_port_read,
	.write = dw_port_write,
	.set_speed = dw_port_set_speed,
	.reset = dw_port_reset,
	.delay_us = dw_port_delay_us,
};

const struct dw1000_spi_ops *dw_port_ops(void)
{
	return &dw_port_ops_table;
}
