/* The radio as the engines see it: an ops table plus a context pointer (libdw1000's shape), so
 * the same engine code drives a DW1000 over SPI on the anchor and the deck, and a simulated
 * radio on the host. The engines never block: the platform calls their on_event() handler for
 * each radio interrupt and when their returned deadline passes. */
#ifndef UWBLOC_RADIO_H
#define UWBLOC_RADIO_H

#include "uwbloc/port.h"

/* A DW1000 timestamp: 40-bit counter of 15.65 ps ticks, held in the low bits. */
typedef uint64_t uwb_ts;
#define UWB_TS_MASK ((uint64_t)0xFFFFFFFFFFULL)

enum radio_event {
	RADIO_EVENT_INIT = 0,        /* first call after init: start work */
	RADIO_EVENT_TIMEOUT,         /* the deadline an engine returned has passed */
	RADIO_EVENT_PACKET_RECEIVED, /* a frame with a good FCS is in the receive buffer */
	RADIO_EVENT_PACKET_SENT,     /* the last transmission left the antenna */
	RADIO_EVENT_RX_TIMEOUT,      /* the receiver's own timeout fired */
	RADIO_EVENT_RX_FAILED,       /* a frame was received with errors (bad FCS, PHY error) */
};

/* Delayed transmissions start on this grid of the radio's clock (the DW1000's DX_TIME ignores
 * the low 9 bits), so a sender that must announce its transmit time picks `at` on it. */
#define RADIO_TX_AT_GRID ((uwb_ts)512)

enum radio_tx_flags {
	RADIO_TX_RX_AFTER = 1u << 0, /* turn the receiver on as soon as the frame is sent */
};

/* Every op reports failure (a refused command, a failed SPI transaction): 0 or a negative
 * UWBLOC_ERR_*. An engine that cannot trust the radio's state after a failure restarts it
 * (radio_listen()) or gives the exchange up, and retries later. */
struct radio_ops {
	/* Start an immediate transmission of frame[0..len) (without FCS; the radio appends it).
	 * Completion is signalled by RADIO_EVENT_PACKET_SENT. */
	int (*tx_start)(void *user, const uint8_t *frame, size_t len, unsigned flags);
	/* Turn the receiver on until a frame arrives. The receiver must be off: after a frame,
	 * an RX event or trx_off (a receiver left on must be switched off first). */
	int (*rx_start)(void *user);
	/* Turn transmitter and receiver off. */
	int (*trx_off)(void *user);
	/* Copy the received frame (without FCS) into buf; returns its length or a negative error. */
	int (*rx_read)(void *user, uint8_t *buf, size_t cap);
	/* Timestamps of the last transmission and reception (antenna-delay compensated by the
	 * radio if it was configured to; 40 bits) into *ts. */
	int (*tx_timestamp)(void *user, uwb_ts *ts);
	int (*rx_timestamp)(void *user, uwb_ts *ts);
	/* Transmit frame[0..len) so that it leaves at radio time `at` (40 bits, on the
	 * RADIO_TX_AT_GRID; the receiver stays off until then). tx_timestamp() then reports `at`
	 * plus the radio's TX antenna delay. Returns UWBLOC_ERR_TIMEOUT, sending nothing, when
	 * `at` is too close or already past. May be NULL: only the TDoA anchor needs it. */
	int (*tx_start_at)(void *user, const uint8_t *frame, size_t len, unsigned flags, uwb_ts at);
};

struct radio {
	const struct radio_ops *ops;
	void *user;
};

/* Listen afresh: transceiver off (a receiver still on from RADIO_TX_RX_AFTER, or waiting for a
 * frame that never came, is not re-enabled in place: the DW1000 needs TRXOFF first), then
 * receive. Returns 0 or the first op's error. */
static inline int radio_listen(struct radio r)
{
	int err = r.ops->trx_off(r.user);
	return err < 0 ? err : r.ops->rx_start(r.user);
}

#endif
