/* The Crazyflie's ranging engine: ranges each configured anchor in turn and keeps the
 * distance table the host polls. An event handler: never blocks, returns its next deadline. */
#ifndef UWBLOC_TAG_ENGINE_H
#define UWBLOC_TAG_ENGINE_H

#include "uwbloc/dist_table.h"
#include "uwbloc/twr_initiator.h"

/* What tag_engine_init() takes. The engine keeps each part in one place only: the exchange
 * settings in twr.cfg, the table settings and the anchors in the table. */
struct tag_config {
	struct twr_initiator_config twr;
	struct dist_table_config table;
	uint32_t ranging_gap_us;  /* idle time between two rangings */
	uint8_t anchor_count;
	uint8_t anchor_ids[PROTO_MAX_ANCHORS]; /* 0-255, no repeats; ranged at address_anchor_of(id) */
};

struct tag_engine {
	struct twr_initiator twr;
	struct dist_table table;
	uint32_t ranging_gap_us;
	uint8_t current;          /* index of the anchor being ranged */
	bool ranging;             /* an exchange is under way */
	uwbloc_time_us next_start;
};

/* The deck's configuration from the engine-parameter table (PROTO_PARAM_TAG_*): tag `slot`
 * (address_tag_of), the network's PAN, anchors 0 .. PROTO_PARAM_TAG_DEFAULT_ANCHORS - 1, no
 * onboard eq. 5.2 correction, antenna delays left to the radio. */
void tag_config_default(struct tag_config *cfg, uint8_t slot);
int tag_engine_init(struct tag_engine *tag, const struct tag_config *cfg, struct radio radio);
uwbloc_time_us tag_engine_on_event(struct tag_engine *tag, enum radio_event ev, uwbloc_time_us now);
/* Replace the anchors and the eq. 5.2 settings (an app_config_set from the host). */
int tag_engine_configure(struct tag_engine *tag, const uint8_t *anchor_ids, size_t count,
			 uint16_t threshold_mm, uint16_t rho_permille);

#endif
