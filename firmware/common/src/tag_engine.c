/* Round-robin ranging of the configured anchors (seed 4.1.1): every exchange, good or failed,
 * lands in the distance table, so a dead anchor shows as held values, never as a stall. With
 * time slots the same round robin runs inside the tag's slot (tdma.c). */
#include "uwbloc/tag_engine.h"

#include "uwbloc/address.h"
#include "uwbloc/proto/proto_uwb.h"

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
		.slot_count = PROTO_PARAM_TDMA_DEFAULT_SLOTS,
		.slot = PROTO_SLOT_AUTO,
		.follow_room = true,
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

int tag_engine_check_slots(uint8_t slot, uint8_t slot_count)
{
	if (slot_count > PROTO_MAX_SLOTS || (slot_count > 0u && slot != PROTO_SLOT_AUTO && slot >= slot_count) ||
	    (slot_count == 0u && slot != 0u && slot != PROTO_SLOT_AUTO))
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

static uint8_t tag_engine_address_slot(const struct tag_engine *tag)
{
	return (uint8_t)(tag->twr.cfg.address - PROTO_ADDR_TAG_BASE);
}

/* The slot a setting means for this tag (PROTO_SLOT_AUTO: its address's slot, as Bitcraze's
 * TDMA takes the radio address modulo the slot count). */
static uint8_t tag_engine_slot_of(const struct tag_engine *tag, uint8_t slot, uint8_t slot_count)
{
	if (slot_count == 0u)
		return 0u;
	if (slot != PROTO_SLOT_AUTO)
		return slot;
	return (uint8_t)(tag_engine_address_slot(tag) % slot_count);
}

int tag_engine_set_slots(struct tag_engine *tag, uint8_t slot, uint8_t slot_count)
{
	if (tag == NULL)
		return UWBLOC_ERR_ARG;
	int err = tag_engine_check_slots(slot, slot_count);
	if (err < 0)
		return err;
	slot = tag_engine_slot_of(tag, slot, slot_count);
	if (slot == tag->tdma.slot && slot_count == tag->tdma.slot_count && (slot_count > 0u || !tag->tdma.follow)) {
		tag->tdma.follow = false;
		return UWBLOC_OK;
	}
	/* The listening times differ per tag and per boot (the seed carries on). */
	uint32_t seed = tag->tdma.rng ^ ((uint32_t)tag->twr.cfg.address * 2654435761u);
	tag->next_start = 0u; /* plan afresh at the next call (the platform makes one after a config_set) */
	return tdma_tag_init(&tag->tdma, slot, slot_count, false, tag_engine_address_slot(tag), seed);
}

int tag_engine_init(struct tag_engine *tag, const struct tag_config *cfg, struct radio radio)
{
	if (tag == NULL || cfg == NULL)
		return UWBLOC_ERR_ARG;
	int err = tag_engine_check_anchors(cfg->anchor_ids, cfg->anchor_count);
	if (err == UWBLOC_OK)
		err = tag_engine_check_slots(cfg->slot, cfg->slot_count);
	if (err < 0)
		return err;
	*tag = (struct tag_engine){0};
	tag->ranging_gap_us = cfg->ranging_gap_us;
	tag->reply_timeout_us = cfg->twr.reply_timeout_us;
	tag->final_cutoff = UWBLOC_NEVER;
	err = twr_initiator_init(&tag->twr, &cfg->twr, radio);
	if (err < 0)
		return err;
	err = tdma_tag_init(&tag->tdma, tag_engine_slot_of(tag, cfg->slot, cfg->slot_count), cfg->slot_count,
			    cfg->follow_room && cfg->slot_count == 0u, tag_engine_address_slot(tag),
			    (uint32_t)cfg->twr.address * 2654435761u);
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

/* A ranging of entry `index` ended (distance 0: failed): into the table, and kept as the latest. */
static void tag_engine_record(struct tag_engine *tag, size_t index, int32_t distance_mm, int result, uwbloc_time_us now)
{
	(void)dist_table_update(&tag->table, index, distance_mm, now);
	tag->last = (struct tag_ranging){
		.anchor_id = tag->table.entry[index].anchor_id, .distance_mm = distance_mm, .result = result,
	};
}

static uint16_t tag_engine_target(const struct tag_engine *tag)
{
	return address_anchor_of(tag->table.entry[tag->current].anchor_id);
}

static void tag_engine_advance(struct tag_engine *tag)
{
	tag->current = (uint8_t)((tag->current + 1u) % tag->table.count);
}

static bool tag_engine_slotted(const struct tag_engine *tag)
{
	return tag->tdma.slot_count > 0u;
}

/* Slots without a schedule: the receiver on for other tags' exchanges (tdma_tag_overheard). */
static void tag_engine_listen(struct tag_engine *tag, uwbloc_time_us now)
{
	if (tag->listening)
		return;
	if (radio_listen(tag->twr.radio) < 0) { /* try again soon; the founding PING still goes out */
		if (tag->next_start > now + PROTO_PARAM_RADIO_RETRY_US)
			tag->next_start = now + PROTO_PARAM_RADIO_RETRY_US;
		return;
	}
	tag->listening = true;
}

static uwbloc_time_us tag_engine_start(struct tag_engine *tag, uwbloc_time_us now)
{
	if (tag->table.count == 0u)
		return UWBLOC_NEVER;
	tag->final_cutoff = UWBLOC_NEVER;
	uwbloc_time_us at = tdma_tag_next_start(&tag->tdma, now);
	if (at > now) { /* our slot is to come, or we listen for the room's schedule */
		tag->next_start = at;
		if (tdma_tag_listening(&tag->tdma, now))
			tag_engine_listen(tag, now);
		return tag->next_start;
	}
	if (tag->listening) { /* a PING from an idle radio */
		(void)tag->twr.radio.ops->trx_off(tag->twr.radio.user);
		tag->listening = false;
	}
	if (tag_engine_slotted(tag)) {
		tag->twr.claim = tdma_tag_claim(&tag->tdma, now);
		tag->final_cutoff = tdma_tag_final_cutoff(&tag->tdma, now);
		tag->twr.cfg.reply_timeout_us = tag->reply_timeout_us < PROTO_PARAM_TDMA_REPLY_TIMEOUT_US
						       ? tag->reply_timeout_us : PROTO_PARAM_TDMA_REPLY_TIMEOUT_US;
	} else {
		tag->twr.claim = (struct tdma_claim){0};
		tag->twr.cfg.reply_timeout_us = tag->reply_timeout_us;
	}
	tag->ranging = true;
	uwbloc_time_us deadline = twr_initiator_start(&tag->twr, tag_engine_target(tag), now);
	if (tag->twr.state == TWR_INIT_DONE) { /* the radio refused: count it and move on */
		tag->ranging = false;
		tag_engine_record(tag, tag->current, 0, tag->twr.result, now);
		tag_engine_advance(tag);
		tdma_tag_exchange_done(&tag->tdma, NULL, now, now);
		tag->next_start = now + (tag->ranging_gap_us ? tag->ranging_gap_us : 1u);
		return tag->next_start;
	}
	return deadline;
}

/* Not ranging: a schedule to hear, or the next start to wait for. */
static uwbloc_time_us tag_engine_idle(struct tag_engine *tag, enum radio_event ev, uwbloc_time_us now)
{
	if (tag->listening && ev == RADIO_EVENT_PACKET_RECEIVED) {
		uint8_t frame[PROTO_UWB_MAX_SIZE];
		int len = tag->twr.radio.ops->rx_read(tag->twr.radio.user, frame, sizeof frame);
		if (len > 0)
			tdma_tag_overheard(&tag->tdma, frame, (size_t)len, now);
	}
	if (tag->listening && (ev == RADIO_EVENT_PACKET_RECEIVED || ev == RADIO_EVENT_RX_FAILED ||
			       ev == RADIO_EVENT_RX_TIMEOUT)) {
		tag->listening = false; /* the receiver stopped with the frame */
		if (tag->tdma.state != TDMA_TAG_HEARD && tdma_tag_listening(&tag->tdma, now))
			tag_engine_listen(tag, now);
		else /* heard: the schedule says when to start */
			return tag_engine_start(tag, now);
	}
	if (ev == RADIO_EVENT_INIT || now >= tag->next_start)
		return tag_engine_start(tag, now);
	return tag->next_start;
}

void tag_engine_suspend(struct tag_engine *tag)
{
	if (tag == NULL)
		return;
	twr_initiator_abort(&tag->twr);
	tag->ranging = false;
	tag->listening = false;
	tag->next_start = 0u;
	tag->final_cutoff = UWBLOC_NEVER;
}

uwbloc_time_us tag_engine_on_event(struct tag_engine *tag, enum radio_event ev, uwbloc_time_us now)
{
	if (tag == NULL)
		return UWBLOC_NEVER;
	if (!tag->ranging)
		return tag_engine_idle(tag, ev, now);
	if (ev == RADIO_EVENT_PACKET_SENT && tag->twr.state == TWR_INIT_PING_SENDING)
		tdma_tag_ping_sent(&tag->tdma, now - tag->twr.started_us);
	if (tag->twr.state == TWR_INIT_WAIT_ANSWER && now >= tag->final_cutoff)
		twr_initiator_abort(&tag->twr); /* a FINAL now would reach into the next slot */
	uwbloc_time_us deadline = tag->twr.state == TWR_INIT_DONE ? UWBLOC_NEVER
								  : twr_initiator_on_event(&tag->twr, ev, now);
	if (tag->twr.state != TWR_INIT_DONE) {
		if (tag->twr.state == TWR_INIT_WAIT_ANSWER && tag->final_cutoff < deadline)
			return tag->final_cutoff;
		return deadline;
	}

	tag->ranging = false;
	tdma_tag_exchange_done(&tag->tdma, tag->twr.answered ? &tag->twr.answer : NULL, tag->twr.started_us, now);
	if (tag->table.count == 0u)
		return UWBLOC_NEVER;
	if (tag->current < tag->table.count && tag->twr.target == tag_engine_target(tag))
		tag_engine_record(tag, tag->current, tag->twr.distance_mm, tag->twr.result, now);
	tag_engine_advance(tag);
	/* In its slot the air is the tag's: the next exchange follows at once if it fits. */
	if (tag->ranging_gap_us == 0u || tag_engine_slotted(tag))
		return tag_engine_start(tag, now);
	tag->next_start = now + tag->ranging_gap_us;
	return tag->next_start;
}
