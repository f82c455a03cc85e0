/* Per-pair means of TDoA measurements between two host polls. */
#include "uwbloc/tdoa_table.h"

void tdoa_table_init(struct tdoa_table *t)
{
	if (t != NULL)
		*t = (struct tdoa_table){0};
}

/* The pair's slot, or a free one, or the least recently measured (a pair no one measures any
 * more, e.g. after an anchor died; its unread sums are counted as lost). */
static struct tdoa_pair *tdoa_table_slot(struct tdoa_table *t, uint8_t a, uint8_t b)
{
	struct tdoa_pair *free_slot = NULL, *oldest = NULL;
	for (size_t i = 0; i < PROTO_TDOA_PAIRS; i++) {
		struct tdoa_pair *p = &t->pair[i];
		if (!p->used) {
			if (free_slot == NULL)
				free_slot = p;
			continue;
		}
		if (p->a == a && p->b == b)
			return p;
		if (oldest == NULL || p->last_us < oldest->last_us)
			oldest = p;
	}
	struct tdoa_pair *p = free_slot != NULL ? free_slot : oldest;
	if (p == NULL)
		return NULL;
	if (p->used && p->count > 0u)
		t->count.evicted_unread++;
	*p = (struct tdoa_pair){.used = true, .a = a, .b = b};
	/* a pushed-out pair must not stay in the latched list under the new pair's name */
	for (size_t k = 0; k < t->fresh_count; k++) {
		if (&t->pair[t->fresh[k]] == p) {
			for (size_t j = k + 1; j < t->fresh_count; j++)
				t->fresh[j - 1] = t->fresh[j];
			t->fresh_count--;
			break;
		}
	}
	return p;
}

int tdoa_table_add(struct tdoa_table *t, uint8_t a, uint8_t b, int32_t tdoa_um, uwbloc_time_us now)
{
	if (t == NULL)
		return UWBLOC_ERR_ARG;
	if (a == b)
		return UWBLOC_ERR_RANGE;
	if (a > b) {
		uint8_t swap = a;
		a = b;
		b = swap;
		tdoa_um = -tdoa_um;
	}
	struct tdoa_pair *p = tdoa_table_slot(t, a, b);
	if (p == NULL)
		return UWBLOC_ERR_NOSPACE;
	if (p->count < UINT16_MAX) { /* a pair measured 65535 times unpolled keeps its first mean */
		p->sum_um += tdoa_um;
		p->sum_t_us += now;
		p->count++;
	}
	p->last_us = now;
	p->total++;
	t->count.added++;
	return UWBLOC_OK;
}

void tdoa_table_latch(struct tdoa_table *t, uwbloc_time_us now)
{
	if (t == NULL)
		return;
	t->fresh_count = 0;
	for (size_t i = 0; i < PROTO_TDOA_PAIRS; i++) {
		struct tdoa_pair *p = &t->pair[i];
		p->latched_count = p->count;
		if (p->count > 0u) {
			int64_t n = p->count;
			p->latched_um = (int32_t)((p->sum_um >= 0 ? p->sum_um + n / 2 : p->sum_um - n / 2) / n);
			p->latched_t_us = (p->sum_t_us + (uint64_t)n / 2u) / (uint64_t)n;
			t->fresh[t->fresh_count++] = (uint8_t)i;
		}
		p->sum_um = 0;
		p->sum_t_us = 0;
		p->count = 0;
	}
	t->latch_seq++;
	t->latch_us = now;
	t->count.latches++;
}
