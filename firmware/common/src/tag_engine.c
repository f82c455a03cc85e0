/* Round-robin ranging of the configured anchors (seed 4.1.1): every exchange, good or failed,
 * lands in the distance table, so a dead anchor shows as held values, never as a stall. */
#include "uwbloc/tag_engine.h"

#include "uwbloc/address.h"

_Static_assert(PROTO_PARAM_TAG_DEFAULT_ANCHORS <= PROTO_MAX_ANCHORS, "the deck's default anchors must fit the table");

void tag_config_default(struct tag_config *cfg, uint8_t slot)
{
	if (cfg == NULL)
		return;
	*cfg = (struct tag_config){
		.twr = {
			.pan_id = PROTO_PAN_ID,
			.address = address_tag_of(slot),
			.reply_timeout_us = PROTO_PARAM_TAG_REPLY_TIMEOUT_US,
			.antenna_delay_ticks = 0, /* compensated by the radio (TX_ANTD, LDE_RXANTD) */
		},
		.table = {.threshold_mm = 0u, .rho_permille = 1000u, .stale_us = PROTO_PARAM_TAG_STALE_US},
		.ranging_gap_us = PROTO_PARAM_TAG_RANGING_GAP_US,
		.anchor_count = PROTO_PARAM_TAG_DEFAULT_ANCHORS,
	};
	for (uint8_t i = 0; i < PROTO_PARAM_TAG_DEFAULT_ANCHORS; i++)
		cfg->anchor_ids[i] = i;
}

/* count anchors, each id once (the host knows an anchor by its id, never by a repeat). */
static int tag_engine_check_anchors(const uint8_t *anchor_ids, size_t count)
{
	if (count > PROTO_MAX_ANCHORS || (anchor_ids == NULL && count > 0u))
		return UWBLOC_ERR_RANGE;
	for (size_t i = 0; i < count; i++)
		for (size_t j = i + 1u; j < count; j++)
			if (anchor_ids[i] == anchor_ids[j])
				return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

int tag_engine_init(struct tag_engine *tag, const struct tag_config *cfg, struct radio radio)
{
	if (tag == NULL || cfg == NULL)
		return UWBLOC_ERR_ARG;
	int err = tag_engine_check_anchors(cfg->anchor_ids, cfg->anchor_count);
	if (err < 0)
		return err;
	*tag = (struct tag_engine){0};
	tag->ranging_gap_us = cfg->ranging_gap_us;
	err = twr_initiator_init(&tag->twr, &cfg->twr, radio);
	if (err < 0)
		return err;
	return dist_table_init(&tag->table, &cfg->table, cfg->anchor_ids, cfg->anchor_count);
}

int tag_engine_configure(struct tag_engine *tag, const uint8_t *anchor_ids, size_t count,
			 uint16_t threshold_mm, uint16_t rho_permille)
{
	if (tag == NULL)
		return UWBLOC_ERR_ARG;
	int err = tag_engine_check_anchors(anchor_ids, count);
	if (err < 0)
		return err;
	if (rho_permille > 1000u)
		return UWBLOC_ERR_RANGE;
	struct dist_table_config table = tag->table.cfg;
	table.threshold_mm = threshold_mm;
	table.rho_permille = rho_permille;
	err = dist_table_init(&tag->table, &table, anchor_ids, count);
	if (err < 0)
		return err;
	/* An exchange under way finishes against its old anchor; its result is dropped below. */
	tag->current = 0;
	return UWBLOC_OK;
}

static uint16_t tag_engine_target(const struct tag_engine *tag)
{
	return address_anchor_of(tag->table.entry[tag->current].anchor_id);
}

static void tag_engine_advance(struct tag_engine *tag)
{
	tag->current = (uint8_t)((tag->current + 1u) % tag->table.count);
}

static uwbloc_time_us tag_engine_start(struct tag_engine *tag, uwbloc_time_us now)
{
	if (tag->table.count == 0u)
		return UWBLOC_NEVER;
	tag->ranging = true;
	uwbloc_time_us deadline = twr_initiator_start(&tag->twr, tag_engine_target(tag), now);
	if (tag->twr.state == TWR_INIT_DONE) { /* the radio refused: count it and move on */
		tag->ranging = false;
		(void)dist_table_update(&tag->table, tag->current, 0, now);
		tag_engine_advance(tag);
		tag->next_start = now + (tag->ranging_gap_us ? tag->ranging_gap_us : 1u);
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
	if (tag->table.count == 0u)
		return UWBLOC_NEVER;
	if (tag->current < tag->table.count && tag->twr.target == tag_engine_target(tag))
		(void)dist_table_update(&tag->table, tag->current, tag->twr.distance_mm, now);
	tag_engine_advance(tag);
	if (tag->ranging_gap_us == 0u)
		return tag_engine_start(tag, now);
	tag->next_start = now + tag->ranging_gap_us;
	return tag->next_start;
}
