/* Radio ops over struct sim_radio (see simradio_cdef.h). Host-only: the firmware's radios are
 * the DW1000 driver. One transmission may be pending per engine call; the medium clears it. */
#include <string.h>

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
	int busy;          /* transmitting, or powered off: a new transmission is refused */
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

static int sim_radio_tx_start(void *user, const uint8_t *frame, size_t len, unsigned flags)
{
	struct sim_radio *r = user;
	if (r->busy || r->tx_pending || len > sizeof r->tx_buf) {
		r->tx_refused++;
		return UWBLOC_ERR_RADIO;
	}
	memcpy(r->tx_buf, frame, len);
	r->tx_len = len;
	r->tx_flags = flags;
	r->tx_pending = 1;
	r->tx_delayed = 0;
	r->rx_enabled = 0; /* half duplex */
	return 0;
}

static int sim_radio_tx_start_at(void *user, const uint8_t *frame, size_t len, unsigned flags, uwb_ts at)
{
	struct sim_radio *r = user;
	uint64_t lead = (at - r->now_ts) & UWB_TS_MASK;
	if (!(r->busy || r->tx_pending || len > sizeof r->tx_buf) &&
	    (lead >= ((uint64_t)1 << 39) || lead < r->tx_min_lead)) {
		r->tx_late++;
		return UWBLOC_ERR_TIMEOUT;
	}
	int err = sim_radio_tx_start(user, frame, len, flags);
	if (err == 0) {
		r->tx_delayed = 1;
		r->tx_at = at & UWB_TS_MASK & ~(RADIO_TX_AT_GRID - 1u);
	}
	return err;
}

static int sim_radio_rx_start(void *user)
{
	struct sim_radio *r = user;
	if (r->busy && !r->tx_pending)
		return UWBLOC_ERR_RADIO;
	r->rx_enabled = 1;
	return 0;
}

static int sim_radio_trx_off(void *user)
{
	struct sim_radio *r = user;
	r->rx_enabled = 0;
	return 0;
}

static int sim_radio_rx_read(void *user, uint8_t *buf, size_t cap)
{
	struct sim_radio *r = user;
	if (!r->rx_valid)
		return UWBLOC_ERR_STATE;
	if (r->rx_len > cap)
		return UWBLOC_ERR_NOSPACE;
	memcpy(buf, r->rx_buf, r->rx_len);
	return (int)r->rx_len;
}

static int sim_radio_tx_timestamp(void *user, uwb_ts *ts)
{
	*ts = ((struct sim_radio *)user)->tx_ts;
	return 0;
}

static int sim_radio_rx_timestamp(void *user, uwb_ts *ts)
{
	*ts = ((struct sim_radio *)user)->rx_ts;
	return 0;
}

static const struct radio_ops sim_radio_ops_table = {
	sim_radio_tx_start, sim_radio_rx_start, sim_radio_trx_off,
	sim_radio_rx_read, sim_radio_tx_timestamp, sim_radio_rx_timestamp, sim_radio_tx_start_at,
};

static const struct radio_ops *sim_radio_ops(void) { return &sim_radio_ops_table; }
