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
	/* delayed transmission (tx_start_at): the medium sends the pending frame at tx_at; it
	 * fills now_ts (this radio's clock now) before each event so a time already past, or
	 * closer than tx_min_lead ticks, is refused as the DW1000 refuses it */
	int tx_delayed;
	uint64_t tx_at;
	uint64_t now_ts;
	uint64_t tx_min_lead;
	uint32_t tx_late;
};
const struct radio_ops *sim_radio_ops(void);
