/* The Python-callback radio ops of core_glue.c plus delayed transmission, for the TDoA anchor
 * on a test's radio. */
static int py_radio_tx_start_at(void *, const uint8_t *, size_t, unsigned, uint64_t);

static const struct radio_ops uwbloc_py_tdoa_radio_ops_table = {
	py_radio_tx_start, py_radio_rx_start, py_radio_trx_off,
	py_radio_rx_read, py_radio_tx_timestamp, py_radio_rx_timestamp, py_radio_tx_start_at,
};

static const struct radio_ops *uwbloc_py_tdoa_radio_ops(void) { return &uwbloc_py_tdoa_radio_ops_table; }
