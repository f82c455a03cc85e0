/* The Crazyflie's ranging engine: ranges each configured anchor in turn and keeps the
 * distance table the host polls. An event handler: never blocks, returns its next deadline. */
#ifndef UWBLOC_TAG_ENGINE_H
#define UWBLOC_TAG_ENGINE_H

#include "uwbloc/dist_table.h"
#include "uwbloc/twr_initiator.h"

struct tag_config {
	struct twr_initiator_config twr;
	struct dist_table_config table;
	uint32_t ranging_gap_us;  /* idle time between two rangings */
	uint8_t anchor_count;
	uint8_t anchor_ids[PROTO_MAX_ANCHORS]; /* anchor short address = id */
};

struct tag_engine {
	struct tag_config cfg;
	struct twr_initiator twr;
	struct dist_table table;
	uint8_t current;          /* index of the anchor being ranged */
	bool ranging;             /* an exchange is under way */
	uwbloc_time_us next_start;
};

int tag_engine_init(struct tag_engine *tag, const struct tag_config *cfg, struct radio radio);
uwbloc_time_us tag_engine_on_event(struct tag_engine *tag, enum radio_event ev, uwbloc_time_us now);
/* Replace the anchors and the eq. 5.2 settings (an app_config_set from the host). */
int tag_engine_configure(struct tag_engine *tag, const uint8_t *anchor_ids, size_t count,
			 uint16_t threshold_mm, uint16_t rho_permille);

#endif
