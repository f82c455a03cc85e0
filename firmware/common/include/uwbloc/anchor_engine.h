/* The anchor's responder: answers PINGs addressed to it (from a tag, or from another anchor
 * during self-localization) and sends a REPORT after the FINAL. Replies go out straight from the
 * receive event, as on the Loco anchors: the asymmetric formula absorbs whatever reply time that
 * gives. A LOCALIZE token addressed to the anchor hands it to its localize engine (seed 4.3.2)
 * until the token is passed on; the platform keeps calling anchor_engine_on_event() only. */
#ifndef UWBLOC_ANCHOR_ENGINE_H
#define UWBLOC_ANCHOR_ENGINE_H

#include "uwbloc/localize_engine.h"

enum anchor_state {
	ANCHOR_LISTEN = 0,
	ANCHOR_ANSWER_SENDING,
	ANCHOR_WAIT_FINAL,
	ANCHOR_REPORT_SENDING,
};

struct anchor_config {
	uint16_t pan_id;
	uint16_t address;
	uint32_t final_timeout_us; /* give up on an exchange whose FINAL does not come */
	/* Self-localization. Its twr.pan_id and twr.address are taken from above; zero fields get
	 * the LOCALIZE_DEFAULT_* values, so a zero-initialised config is a working one. */
	struct localize_config localize;
};

struct anchor_counters {
	uint32_t pings;
	uint32_t reports;
	uint32_t timeouts;
	uint32_t ignored; /* frames for other addresses, wrong types or sequence numbers */
};

struct anchor_engine {
	struct anchor_config cfg;
	struct radio radio;
	enum anchor_state state;
	uint16_t peer;
	uint8_t seq;
	uwb_ts t2, t3;
	uwbloc_time_us deadline;
	struct anchor_counters count;
	struct localize_engine localize;
};

int anchor_engine_init(struct anchor_engine *a, const struct anchor_config *cfg, struct radio radio);
uwbloc_time_us anchor_engine_on_event(struct anchor_engine *a, enum radio_event ev, uwbloc_time_us now);

#endif
