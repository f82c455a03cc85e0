/* The anchor's responder: answers PINGs addressed to it (from a tag, or from another anchor
 * during self-localization) and sends a REPORT after the FINAL. Replies go out straight from the
 * receive event, as on the Loco anchors: the asymmetric formula absorbs whatever reply time that
 * gives. A LOCALIZE token addressed to the anchor hands it to its localize engine (seed 4.3.2)
 * until the token is passed on; the platform keeps calling anchor_engine_on_event() only.
 *
 * A radio op that fails (an SPI glitch) never leaves the anchor deaf: the engine drops the
 * exchange, restarts the receiver (transceiver off, then on) and, while the radio keeps
 * refusing, tries again every PROTO_PARAM_RADIO_RETRY_US.
 *
 * Time slots (tdma.h): the anchor answers a slotted PING only in the sender's slot of its
 * schedule, and, while it holds a schedule, no unslotted PING at all; a refused PING leaves an
 * exchange under way untouched. */
#ifndef UWBLOC_ANCHOR_ENGINE_H
#define UWBLOC_ANCHOR_ENGINE_H

#include "uwbloc/localize_engine.h"
#include "uwbloc/tdma.h"

enum anchor_state {
	ANCHOR_LISTEN = 0,
	ANCHOR_ANSWER_SENDING,
	ANCHOR_WAIT_FINAL,
	ANCHOR_REPORT_SENDING,
};

struct anchor_config {
	uint32_t final_timeout_us; /* give up on an exchange whose FINAL does not come */
	/* Self-localization; localize.twr also holds the anchor's PAN id and its address,
	 * address_anchor_of(id), which the responder answers at too. */
	struct localize_config localize;
};

struct anchor_counters {
	uint32_t pings;
	uint32_t reports;
	uint32_t timeouts;
	uint32_t ignored;      /* frames for other addresses, wrong types or sequence numbers */
	uint32_t radio_errors; /* radio ops that failed; the receiver is restarted after each */
	uint32_t out_of_slot;  /* PINGs refused by the slot schedule */
};

struct anchor_engine {
	uint32_t final_timeout_us;
	struct radio radio;
	enum anchor_state state;
	bool rx_down;   /* the radio refused to listen: retried at the deadline */
	uint16_t peer;
	uint8_t seq;
	uwb_ts t2, t3;
	uwbloc_time_us deadline;
	struct anchor_counters count;
	struct tdma_schedule tdma;
	struct localize_engine localize; /* localize.twr.cfg: our PAN id and address */
};

/* Anchor `id`'s configuration from the engine-parameter table (PROTO_PARAM_ANCHOR_*,
 * PROTO_PARAM_LOCALIZE_*), on the network's PAN. */
void anchor_config_default(struct anchor_config *cfg, uint8_t id);
/* UWBLOC_ERR_RANGE for a zero final timeout or an address that is not an anchor's. */
int anchor_engine_init(struct anchor_engine *a, const struct anchor_config *cfg, struct radio radio);
uwbloc_time_us anchor_engine_on_event(struct anchor_engine *a, enum radio_event ev, uwbloc_time_us now);

#endif
