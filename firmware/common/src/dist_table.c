/* Onboard handling of bad readings (seed 5.3.2): TWR fails often, and a failure reads as 0. The
 * table keeps the last valid value instead, and limits jumps larger than delta-d (eq. 5.2). */
#include "uwbloc/dist_table.h"

int dist_table_init(struct dist_table *t, const struct dist_table_config *cfg,
		    const uint8_t *anchor_ids, size_t count)
{
	if (t == NULL || cfg == NULL || (anchor_ids == NULL && count > 0) || count > PROTO_MAX_ANCHORS)
		return UWBLOC_ERR_ARG;
	if (cfg->rho_permille > 1000u)
		return UWBLOC_ERR_RANGE;
	*t = (struct dist_table){0};
	t->cfg = *cfg;
	t->count = (uint8_t)count;
	for (size_t i = 0; i < count; i++)
		t->entry[i].anchor_id = anchor_ids[i];
	return UWBLOC_OK;
}

/* Eq. 5.2: d_t = d_{t-1} + rho (d_t - d_{t-1}) when |d_t - d_{t-1}| > delta-d. */
static int32_t dist_table_limit(const struct dist_table_config *cfg, int32_t prev, int32_t measured,
				bool *corrected)
{
	int64_t step = (int64_t)measured - prev;
	int64_t mag = step < 0 ? -step : step;
	*corrected = cfg->threshold_mm != 0u && mag > (int64_t)cfg->threshold_mm;
	if (!*corrected)
		return measured;
	return (int32_t)(prev + step * (int64_t)cfg->rho_permille / 1000);
}

int dist_table_update(struct dist_table *t, size_t index, int32_t measured_mm, uwbloc_time_us now)
{
	if (t == NULL || index >= t->count)
		return UWBLOC_ERR_ARG;
	struct dist_entry *e = &t->entry[index];
	e->rangings++;
	t->seq++;
	if (measured_mm <= 0) {
		/* Zero-replacement: the host keeps getting the last valid value, marked as such. */
		e->failures++;
		e->flags = (uint8_t)((e->flags & (PROTO_DIST_FLAG_VALID | PROTO_DIST_FLAG_FRESH)) |
				     PROTO_DIST_FLAG_REPLACED);
		return UWBLOC_OK;
	}
	bool corrected = false;
	int32_t value = measured_mm;
	if (e->flags & PROTO_DIST_FLAG_VALID)
		value = dist_table_limit(&t->cfg, e->value_mm, measured_mm, &corrected);
	if (corrected)
		e->corrections++;
	e->value_mm = value;
	e->success_us = now;
	t->newest_us = now;
	e->flags = (uint8_t)(PROTO_DIST_FLAG_VALID | PROTO_DIST_FLAG_FRESH |
			     (corrected ? PROTO_DIST_FLAG_CORRECTED : 0u));
	e->reported = false; /* a new reading: no reply has carried it yet */
	return UWBLOC_OK;
}

uint32_t dist_table_age_ms(const struct dist_table *t, size_t index, uwbloc_time_us now, uint32_t cap)
{
	if (t == NULL || index >= t->count || !(t->entry[index].flags & PROTO_DIST_FLAG_VALID))
		return cap;
	uwbloc_time_us then = t->entry[index].success_us;
	uint64_t ms = now > then ? (now - then) / 1000u : 0u;
	return ms > cap ? cap : (uint32_t)ms;
}

uint8_t dist_table_flags(const struct dist_table *t, size_t index, uwbloc_time_us now)
{
	if (t == NULL || index >= t->count)
		return 0;
	const struct dist_entry *e = &t->entry[index];
	uint8_t flags = e->flags;
	bool old = !(flags & PROTO_DIST_FLAG_VALID) || now - e->success_us > t->cfg.stale_us;
	if (t->cfg.stale_us != 0u && old)
		flags = (uint8_t)(flags | PROTO_DIST_FLAG_STALE);
	return flags;
}

void dist_table_reported(struct dist_table *t, size_t first, size_t count, uint8_t seq)
{
	if (t == NULL)
		return;
	for (size_t i = first; i < first + count && i < t->count; i++) {
		struct dist_entry *e = &t->entry[i];
		if ((e->flags & PROTO_DIST_FLAG_FRESH) != 0u) {
			e->reported = true;
			e->reported_seq = seq;
		}
	}
}

void dist_table_seen(struct dist_table *t, size_t first, size_t count, uint8_t seen_seq)
{
	if (t == NULL)
		return;
	for (size_t i = first; i < first + count && i < t->count; i++) {
		struct dist_entry *e = &t->entry[i];
		if (e->reported && e->reported_seq == seen_seq) {
			e->flags = (uint8_t)(e->flags & ~PROTO_DIST_FLAG_FRESH);
			e->reported = false;
		}
	}
}
