/* Radio ops whose functions are Python callbacks: a RadioPort (engines.py; the tests' radios,
 * NullRadio for replay). The simulator's radios are C ops (simradio_glue.c). cffi defines the
 * extern "Python" functions; C code that names them needs these forward declarations. */
static int py_radio_tx_start(void *, const uint8_t *, size_t, unsigned);
static int py_radio_rx_start(void *);
static int py_radio_trx_off(void *);
static int py_radio_rx_read(void *, uint8_t *, size_t);
static int py_radio_tx_timestamp(void *, uwb_ts *);
static int py_radio_rx_timestamp(void *, uwb_ts *);

static const struct radio_ops uwbloc_py_radio_ops_table = {
	py_radio_tx_start, py_radio_rx_start, py_radio_trx_off,
	py_radio_rx_read, py_radio_tx_timestamp, py_radio_rx_timestamp,
};

static const struct radio_ops *uwbloc_py_radio_ops(void) { return &uwbloc_py_radio_ops_table; }
