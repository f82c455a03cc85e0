/* SPI ops whose functions are Python callbacks, for the DW1000 driver tests (the register model
 * plays the chip). cffi defines the extern "Python" functions; these forward declarations let
 * the tables below name them. */
#include "uwbloc/dw1000.h"

static int dw1000_py_spi_read(void *, const uint8_t *, size_t, uint8_t *, size_t);
static int dw1000_py_spi_write(void *, const uint8_t *, size_t, const uint8_t *, size_t);
static void dw1000_py_set_speed(void *, enum dw1000_spi_speed);
static void dw1000_py_reset(void *);
static void dw1000_py_delay_us(void *, uint32_t);

static const struct dw1000_spi_ops dw1000_py_ops_with_reset = {
	dw1000_py_spi_read, dw1000_py_spi_write, dw1000_py_set_speed, dw1000_py_reset,
	dw1000_py_delay_us,
};

static const struct dw1000_spi_ops dw1000_py_ops_soft_reset = {
	dw1000_py_spi_read, dw1000_py_spi_write, dw1000_py_set_speed, NULL, dw1000_py_delay_us,
};

static const struct dw1000_spi_ops *dw1000_py_spi_ops(int with_reset)
{
	return with_reset ? &dw1000_py_ops_with_reset : &dw1000_py_ops_soft_reset;
}

/* Calls through a struct radio, so a test can drive the driver exactly as an engine does
 * (the ops table's members are opaque to Python). */
static int dw1000_py_radio_tx_start(struct radio r, const uint8_t *frame, size_t len, unsigned flags)
{
	return r.ops->tx_start(r.user, frame, len, flags);
}
static int dw1000_py_radio_tx_start_at(struct radio r, const uint8_t *frame, size_t len, unsigned flags, uwb_ts at)
{
	return r.ops->tx_start_at(r.user, frame, len, flags, at);
}
static int dw1000_py_radio_rx_start(struct radio r) { return r.ops->rx_start(r.user); }
static int dw1000_py_radio_trx_off(struct radio r) { return r.ops->trx_off(r.user); }
static int dw1000_py_radio_rx_read(struct radio r, uint8_t *buf, size_t cap)
{
	return r.ops->rx_read(r.user, buf, cap);
}
static int dw1000_py_radio_tx_timestamp(struct radio r, uwb_ts *ts) { return r.ops->tx_timestamp(r.user, ts); }
static int dw1000_py_radio_rx_timestamp(struct radio r, uwb_ts *ts) { return r.ops->rx_timestamp(r.user, ts); }
