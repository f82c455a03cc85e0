/* cffi declarations of the DW1000 driver (firmware/common/include/uwbloc/dw1000.h) and of the
 * SPI ops whose functions are Python callbacks (dw1000_glue.c): the firmware tests drive the
 * real driver against the register model in tests/firmware/dw1000_model.py. */
enum dw1000_spi_speed { DW1000_SPI_SLOW, DW1000_SPI_FAST, ... };

struct dw1000_spi_ops { ...; };

struct dw1000_config {
	uint8_t channel; uint8_t preamble_code; uint16_t pan_id; uint16_t short_addr;
	uint16_t tx_antenna_delay; uint16_t rx_antenna_delay; uint32_t rx_timeout_us;
	bool smart_power;
};
struct dw1000_counters {
	uint32_t tx_frames; uint32_t rx_frames; uint32_t rx_errors; uint32_t rx_timeouts;
	uint32_t late_tx; uint32_t spi_errors;
};
struct dw1000_dev {
	struct dw1000_config cfg; uint32_t sys_cfg; bool rx_on; bool tx_on; bool ready;
	struct dw1000_counters count; ...;
};

#define DW1000_DEV_ID_VALUE ...

void dw1000_config_default(struct dw1000_config *cfg);
int dw1000_init(struct dw1000_dev *dev, const struct dw1000_spi_ops *ops, void *user,
		const struct dw1000_config *cfg);
size_t dw1000_header_encode(uint8_t header[3], bool write, uint8_t reg, uint16_t sub);
int dw1000_reg_read(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, uint8_t *data, size_t len);
int dw1000_reg_write(struct dw1000_dev *dev, uint8_t reg, uint16_t sub, const uint8_t *data,
		     size_t len);
int dw1000_dev_id_read(struct dw1000_dev *dev, uint32_t *id);
int dw1000_soft_reset(struct dw1000_dev *dev);
int dw1000_tx_start(struct dw1000_dev *dev, const uint8_t *frame, size_t len, unsigned flags);
int dw1000_tx_start_delayed(struct dw1000_dev *dev, const uint8_t *frame, size_t len,
			    unsigned flags, uwb_ts at, uwb_ts *tx_stamp);
int dw1000_rx_enable(struct dw1000_dev *dev, uint32_t timeout_us);
int dw1000_trx_off(struct dw1000_dev *dev);
int dw1000_rx_read(struct dw1000_dev *dev, uint8_t *buf, size_t cap);
int dw1000_tx_timestamp(struct dw1000_dev *dev, uwb_ts *ts);
int dw1000_rx_timestamp(struct dw1000_dev *dev, uwb_ts *ts);
int dw1000_sys_time(struct dw1000_dev *dev, uwb_ts *ts);
int dw1000_irq_handle(struct dw1000_dev *dev, enum radio_event *ev);
struct radio dw1000_radio(struct dw1000_dev *dev);

/* SPI ops calling back into Python; `user` is a cffi handle on the test's bus object. */
extern "Python" int dw1000_py_spi_read(void *, const uint8_t *, size_t, uint8_t *, size_t);
extern "Python" int dw1000_py_spi_write(void *, const uint8_t *, size_t, const uint8_t *, size_t);
extern "Python" void dw1000_py_set_speed(void *, enum dw1000_spi_speed);
extern "Python" void dw1000_py_reset(void *);
extern "Python" void dw1000_py_delay_us(void *, uint32_t);
/* with_reset = 0: no reset op, so the driver must use its soft reset. */
const struct dw1000_spi_ops *dw1000_py_spi_ops(int with_reset);
/* Calls through a struct radio's ops, as the engines make them. */
int dw1000_py_radio_tx_start(struct radio r, const uint8_t *frame, size_t len, unsigned flags);
int dw1000_py_radio_tx_start_at(struct radio r, const uint8_t *frame, size_t len, unsigned flags, uwb_ts at);
int dw1000_py_radio_rx_start(struct radio r);
int dw1000_py_radio_trx_off(struct radio r);
int dw1000_py_radio_rx_read(struct radio r, uint8_t *buf, size_t cap);
int dw1000_py_radio_tx_timestamp(struct radio r, uwb_ts *ts);
int dw1000_py_radio_rx_timestamp(struct radio r, uwb_ts *ts);
