/* The Crazyflie's ranging engine: ranges each configured anchor in turn and keeps the
 * distance table the host polls. An event handler: never blocks, returns its next deadline.
 * With time slots (slot_count > 0, tdma.h) it ranges only in its own slot of the room's
 * superframe, back to back while an exchange still fits, and listens for the schedule when it
 * holds none. */
#ifndef UWBLOC_TAG_ENGINE_H
#define UWBLOC_TAG_ENGINE_H

#include "uwbloc/dist_table.h"
#include "uwbloc/twr_initiator.h"

/* What tag_engine_init() takes. The engine keeps each part in one place only: the exchange
 * settings in twr.cfg, the table settings and the anchors in the table. */
struct tag_config {
	struct twr_initiator_config twr;
	struct dist_table_config table;
	uint32_t ranging_gap_us;  /* idle time between two rangings (without slots) */
	uint8_t slot_count;       /* 0: no slots */
	uint8_t slot;             /* below slot_count, or PROTO_SLOT_AUTO: the address's slot modulo slot_count */
	bool follow_room;         /* no slots given: listen at power-on for a room's, and take them */
	uint8_t anchor_count;
	uint8_t anchor_ids[PROTO_MAX_ANCHORS]; /* 0-255, no repeats; ranged at address_anchor_of(id) */
};

/* The latest completed ranging (the exchange under way may already be the next one). */
struct tag_ranging {
	uint8_t anchor_id;
	int32_t distance_mm; /* 0: failed */
	int result;          /* 0, or why it failed */
};

struct tag_engine {
	struct twr_initiator twr;
	struct dist_table table;
	struct tdma_tag tdma;
	uint32_t ranging_gap_us;
	uint32_t reply_timeout_us; /* without slots; in its slot at most PROTO_PARAM_TDMA_REPLY_TIMEOUT_US */
	uint8_t current;          /* index of the anchor being ranged */
	bool ranging;             /* an exchange is under way */
	bool listening;           /* the receiver is on for the slot schedule (tdma LISTEN) */
	uwbloc_time_us next_start;
	uwbloc_time_us final_cutoff; /* no FINAL after this in the exchange under way */
	struct tag_ranging last;
};

/* The deck's configuration from the engine-parameter table (PROTO_PARAM_TAG_*,
 * PROTO_PARAM_TDMA_DEFAULT_SLOTS): tag `slot` (address_tag_of; the last byte of the Crazyradio
 * address), the network's PAN, anchors 0 .. PROTO_PARAM_TAG_DEFAULT_ANCHORS - 1, no onboard
 * eq. 5.2 correction, antenna delays left to the radio, the time slot from the address. */
void tag_config_default(struct tag_config *cfg, uint8_t slot);
int tag_engine_init(struct tag_engine *tag, const struct tag_config *cfg, struct radio radio);
uwbloc_time_us tag_engine_on_event(struct tag_engine *tag, enum radio_event ev, uwbloc_time_us now);
/* Replace the anchors and the eq. 5.2 settings (an app_config_set from the host). */
int tag_engine_configure(struct tag_engine *tag, const uint8_t *anchor_ids, size_t count,
			 uint16_t threshold_mm, uint16_t rho_permille);
/* Take time slot `slot` of `slot_count` (0: no slots; PROTO_SLOT_AUTO: the address's slot
 * modulo slot_count); UWBLOC_ERR_RANGE when they do not fit. The host's word is final: the tag
 * no longer follows the room. An unchanged setting keeps the schedule, a new one listens for
 * it afresh from the engine's next call (the platform calls it, RADIO_EVENT_TIMEOUT, after a
 * config_set). */
int tag_engine_set_slots(struct tag_engine *tag, uint8_t slot, uint8_t slot_count);
/* Both checks of a configuration change before any of it is applied (app_config_set). */
int tag_engine_check_slots(uint8_t slot, uint8_t slot_count);
/* Stop ranging (the deck switches to TDoA, tag_node.h): the exchange under way is dropped and
 * nothing enters the table; the next RADIO_EVENT_INIT starts afresh with the same anchors,
 * settings and slot. The radio is the caller's to stop. */
void tag_engine_suspend(struct tag_engine *tag);

#endif
