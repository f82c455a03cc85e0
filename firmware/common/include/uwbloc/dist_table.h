/* The tag's onboard distance table (seed 4.1.1, 5.3.2): the latest distance to each anchor,
 * with zero-replacement (a failed ranging keeps the last valid value), the eq. 5.2 threshold
 * correction, per-anchor counters, and the age of each value. The host polls it. */
#ifndef UWBLOC_DIST_TABLE_H
#define UWBLOC_DIST_TABLE_H

#include "uwbloc/port.h"
#include "uwbloc/proto/proto_common.h"

struct dist_table_config {
	uint16_t threshold_mm;  /* eq. 5.2 delta-d; 0 disables the correction */
	uint16_t rho_permille;  /* eq. 5.2 rho, in 1/1000 */
	uint32_t stale_us;      /* an entry without a success for this long is flagged STALE */
};

struct dist_entry {
	uint8_t anchor_id;        /* 0-255 */
	uint8_t flags;            /* PROTO_DIST_FLAG_* */
	bool reported;            /* a reply carried this FRESH reading ... */
	uint8_t reported_seq;     /* ... the reply with this table seq */
	int32_t value_mm;         /* what the host gets; 0 until the first success */
	uwbloc_time_us success_us; /* time of the last successful ranging */
	uint32_t rangings;
	uint32_t failures;
	uint32_t corrections;
};

struct dist_table {
	struct dist_table_config cfg;
	uint8_t count;
	uint8_t seq;              /* counts completed rangings, mod 256 */
	uwbloc_time_us newest_us; /* time of the newest successful ranging */
	struct dist_entry entry[PROTO_MAX_ANCHORS];
};

int dist_table_init(struct dist_table *t, const struct dist_table_config *cfg,
		    const uint8_t *anchor_ids, size_t count);
/* Record one ranging result for entry `index`: measured_mm == 0 is a failed ranging. */
int dist_table_update(struct dist_table *t, size_t index, int32_t measured_mm, uwbloc_time_us now);
/* Flags of an entry as seen at `now` (adds STALE). */
uint8_t dist_table_flags(const struct dist_table *t, size_t index, uwbloc_time_us now);
/* Age of the entry's last success in ms at `now`, saturating at `cap`. */
uint32_t dist_table_age_ms(const struct dist_table *t, size_t index, uwbloc_time_us now, uint32_t cap);
/* FRESH lasts until the host acknowledges it, so a reading survives a lost reply: a reply with
 * table seq `seq` carrying entries first..first+count-1 marks their FRESH readings as reported
 * in it (dist_table_reported); a later request naming that seq as seen (app_poll.seen_seq)
 * clears FRESH for exactly those readings (dist_table_seen). A reading that arrived after the
 * reply, or whose reply was lost, stays FRESH. */
void dist_table_reported(struct dist_table *t, size_t first, size_t count, uint8_t seq);
void dist_table_seen(struct dist_table *t, size_t first, size_t count, uint8_t seen_seq);

#endif
