/* The base station's core (seed 4.3.2): a radio at PROTO_ADDR_BASE_STATION between the host's
 * serial link and the anchors. On the host's serial_start_localize it starts the token sequence
 * (its own localize engine, which ranges nothing: it hands the token to the first anchor and
 * takes it back at the end); it forwards every uwb_anchor_range and uwb_localize_done of the
 * session as serial_anchor_range / serial_localize_done; and it ends the session with a final
 * serial_localize_done, either when the token returns (answered = anchors that held the token,
 * missing = the others; end = COMPLETE) or, if the token is lost, after a silence long enough for
 * any healthy sequence (end = GAVE_UP; answered = anchors whose turn was reported). Masks have
 * bit i for the request's anchor_ids[i].
 *
 * The platform owns the serial framing: it decodes frames (serial_frame_rx), answers
 * serial_status_request itself (it has the radio's counters; b->state is the base state), calls
 * base_bridge_start() for serial_start_localize, and frames what the bridge sends through its
 * sink (serial_frame_encode). Radio events and deadlines as for every engine. */
#ifndef UWBLOC_BASE_BRIDGE_H
#define UWBLOC_BASE_BRIDGE_H

#include "uwbloc/localize_engine.h"
#include "uwbloc/proto/proto_serial.h"

struct base_sink {
	/* One encoded serial message ([type][fields], no framing) for the host. Returns 0 or a
	 * negative error (counted; the bridge never waits for the link). */
	int (*send)(void *user, const uint8_t *msg, size_t len);
	void *user;
};

struct base_bridge_config {
	/* The token engine: twr.address is the base station's (PROTO_ADDR_BASE_STATION), twr.pan_id
	 * the network's; ack timeout and tries as the anchors'. */
	struct localize_config token;
	uint32_t silence_margin_us; /* added to the computed silence limit before giving up */
};

struct base_bridge_counters {
	uint32_t uwb_rx;      /* frames received */
	uint32_t forwarded;   /* serial messages sent to the host */
	uint32_t ignored;     /* frames not for the bridge, or of another session */
	uint32_t sink_errors; /* messages the serial link refused */
	uint32_t sessions;    /* sequences started */
	uint32_t gave_up;     /* sequences ended by the silence limit */
	uint32_t radio_errors; /* receiver starts the radio refused (retried) */
};

struct base_bridge {
	uint32_t silence_margin_us;
	struct radio radio;
	struct base_sink sink;
	struct localize_engine token; /* token.twr.cfg: our PAN id and address */
	uint8_t state;        /* PROTO_BASE_STATE_IDLE or PROTO_BASE_STATE_LOCALIZING */
	uint8_t session;      /* the current (or last) session */
	uint8_t anchor_count; /* anchors of the session: the request's (and the token's) list */
	uint16_t heard_mask;  /* list indices whose LOCALIZE_DONE arrived */
	uwbloc_time_us silence_us; /* no frame of the session for this long: give up */
	uwbloc_time_us watchdog;
	uwbloc_time_us rx_retry;   /* the radio refused to listen: try again then (else NEVER) */
	uwbloc_time_us deadline; /* what the bridge wants to be called at; every call updates it */
	struct base_bridge_counters count;
};

/* The base station's configuration from the engine-parameter table: PROTO_ADDR_BASE_STATION on
 * the network's PAN, PROTO_PARAM_LOCALIZE_* for the token, PROTO_PARAM_BASE_SILENCE_MARGIN_US. */
void base_bridge_config_default(struct base_bridge_config *cfg);
int base_bridge_init(struct base_bridge *b, const struct base_bridge_config *cfg, struct radio radio,
		     struct base_sink sink);

/* The host asked for a self-localization sequence. Returns UWBLOC_OK, UWBLOC_ERR_STATE while a
 * sequence runs, UWBLOC_ERR_RANGE for a request that cannot run (no anchors, ids not strictly
 * ascending, no rangings or pair timeout; the platform answers errors with serial_error). The
 * next deadline is then base_bridge_deadline(). */
int base_bridge_start(struct base_bridge *b, const struct proto_serial_start_localize *req, uwbloc_time_us now);

uwbloc_time_us base_bridge_on_event(struct base_bridge *b, enum radio_event ev, uwbloc_time_us now);

uwbloc_time_us base_bridge_deadline(const struct base_bridge *b);

#endif
