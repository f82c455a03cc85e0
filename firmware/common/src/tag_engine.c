/* Round-robin ranging of the configured anchors (seed 4.1.1): every exchange, good or failed,
 * lands in the distance table, so a dead anchor shows as held values, never as a stall. */
#include "uwbloc/tag_engine.h"

static int tag_engine_check(const struct tag_config *cfg)
{
	if (cfg->anchor_count > PROTO_MAX_ANCHORS)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

int tag_engine_init(struct tag_engine *tag, const struct tag_config *cfg, struct radio radio)
{
	if (tag == NULL || cfg == NULL)
		return UWBLOC_ERR_ARG;
	int err = tag_engine_check(cfg);
	if (err < 0)
		return err;
	*tag = (struct tag_engine){0};
	tag->cfg = *cfg;
	err = twr_initiator_init(&tag->twr, &cfg->twr, radio);
	if (err < 0)
		return err;
	return dist_table_init(&tag->table, &cfg->table, cfg->anchor_ids, cfg->anchor_count);
}

int tag_engine_configure(struct tag_engine *tag, const uint8_t *anchor_ids, size_t count,
			 uint16_t threshold_mm, uint16_t rho_permille)
{
	if (tag == NULL || (anchor_ids == NULL && count > 0))
		return UWBLOC_ERR_ARG;
	if (count > PROTO_MAX_ANCHORS || rho_permille > 1000u)
		return UWBLOC_ERR_RANGE;
	struct dist_table_config table = tag->cfg.table;
	table.threshold_mm = threshold_mm;
	table.rho_permille = rho_permille;
	int err = dist_table_init(&tag->table, &table, anchor_ids, count);
	if (err < 0)
		return err;
	tag->cfg.table = table;
	tag->cfg.anchor_count = (uint8_t)count;
	for (size_t i = 0; i < count; i++)
		tag->cfg.anchor_ids[i] = anchor_ids[i];
	/* An exchange under way finishes against its old anchor; its result is dropped below. */
	tag->current = 0;
	return UWBLOC_OK;
}

static uwbloc_time_us tag_engine_start(struct tag_engine *tag, uwbloc_time_us now)
{
	if (tag->cfg.anchor_count == 0u)
		return UWBLOC_NEVER;
	tag->ranging = true;
	uint16_t target = tag->cfg.anchor_ids[tag->current];
	uwbloc_time_us deadline = twr_initiator_start(&tag->twr, target, now);
	if (tag->twr.state == TWR_INIT_DONE) { /* the radio refused: count it and move on */
		tag->ranging = false;
		(void)dist_table_update(&tag->table, tag->current, 0, now);
		tag->current = (uint8_t)((tag->current + 1u) % tag->cfg.anchor_count);
		tag->next_start = now + (tag->cfg.ranging_gap_us ? tag->cfg.ranging_gap_us : 1u);
		return tag->next_start;
	}
	return deadline;
}

uwbloc_time_us tag_engine_on_event(struct tag_engine *tag, enum radio_event ev, uwbloc_time_us now)
{
	if (tag == NULL)
		return UWBLOC_NEVER;
	if (!tag->ranging) {
		if (ev == RADIO_EVENT_INIT || now >= tag->next_start)
			return tag_engine_start(tag, now);
		return tag->next_start;
	}
	uwbloc_time_us deadline = twr_initiator_on_event(&tag->twr, ev, now);
	if (tag->twr.state != TWR_INIT_DONE)
		return deadline;

	tag->ranging = false;
	if (tag->current < tag->cfg.anchor_count &&
	    tag->twr.target == tag->cfg.anchor_ids[tag->current])
		(void)dist_table_update(&tag->table, tag->current, tag->twr.distance_mm, now);
	if (tag->cfg.anchor_count == 0u)
		return UWBLOC_NEVER;
	tag->current = (uint8_t)((tag->current + 1u) % tag->cfg.anchor_count);
	if (tag->cfg.ranging_gap_us == 0u)
		return tag_engine_start(tag, now);
	tag->next_start = now + tag->cfg.ranging_gap_us;
	return tag->next_start;
}
