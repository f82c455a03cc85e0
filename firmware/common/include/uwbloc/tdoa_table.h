/* The tag's TDoA table, which the host polls (docs/tdoa.md): per anchor pair the mean of the
 * TDoA measurements since the previous poll. An anchor network gives a tag a TDoA every slot
 * (2000 a second with 8 anchors), far more than a 30-byte app-channel page per 15 ms can carry
 * one by one; the mean of one pair's measurements over a poll period, with their count and
 * mean time, carries the same information for a tag that moves little in 15 ms.
 *
 * A poll of page 0 latches the table: the sums collected so far become the latched means the
 * pages report (fresh pairs only, in table order), and collecting starts over. Pairs are kept
 * as (a, b) with a < b: a measurement of (b, a) is stored negated. */
#ifndef UWBLOC_TDOA_TABLE_H
#define UWBLOC_TDOA_TABLE_H

#include "uwbloc/port.h"
#include "uwbloc/proto/proto_common.h"

struct tdoa_pair {
	bool used;
	uint8_t a, b;             /* value = distance to b - distance to a */
	int64_t sum_um;           /* since the last latch */
	uint64_t sum_t_us;        /* sum of the measurement times, for their mean */
	uint16_t count;
	uwbloc_time_us last_us;   /* newest measurement */
	int32_t latched_um;       /* mean at the last latch */
	uint16_t latched_count;   /* 0: nothing new at the last latch */
	uwbloc_time_us latched_t_us;
	uint32_t total;
};

struct tdoa_table_counters {
	uint32_t added;
	uint32_t evicted_unread; /* pairs pushed out before a latch reported them */
	uint32_t latches;
};

struct tdoa_table {
	struct tdoa_pair pair[PROTO_TDOA_PAIRS];
	uint8_t fresh[PROTO_TDOA_PAIRS]; /* indices of the pairs fresh at the last latch */
	uint8_t fresh_count;
	uint8_t latch_seq;
	uwbloc_time_us latch_us;
	struct tdoa_table_counters count;
};

void tdoa_table_init(struct tdoa_table *t);
/* One measurement: distance to b minus distance to a, micrometres, taken at `now`. */
int tdoa_table_add(struct tdoa_table *t, uint8_t a, uint8_t b, int32_t tdoa_um, uwbloc_time_us now);
/* Move every pair's sums into its latched mean and start collecting again. */
void tdoa_table_latch(struct tdoa_table *t, uwbloc_time_us now);

#endif
