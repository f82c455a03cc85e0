/* The simulator's radios (simradio_glue.c): radio ops in C over a plain struct, so an engine
 * reads frames and timestamps without calling back into Python; the medium fills the struct
 * before each event and picks up a pending transmission after it. */
struct sim_radio {
	uint8_t rx_buf[128];
	size_t rx_len;
	int rx_valid;
	uint64_t rx_ts;
	uint64_t tx_ts;
	uint8_t tx_buf[128];
	size_t tx_len;
	unsigned tx_flags;
	int tx_pending;
	int rx_enabled;
	int busy;
	uint32_t tx_refused;
};
const struct radio_ops *sim_radio_ops(void);
