/* One request, one reply, at most 30 bytes each (CRTP). Distances and statistics are paged
 * when more anchors are configured than fit one packet. */
#include "uwbloc/app_server.h"

#include "uwbloc/proto/proto_app.h"
#include "uwbloc/tag_node.h"
#include "uwbloc/tdoa_app.h"

static int app_server_error(int code, uint8_t request_type, uint8_t *reply, size_t cap)
{
	struct proto_app_error err = {.code = (int16_t)code, .request_type = request_type};
	return proto_app_error_encode(&err, reply, cap);
}

static size_t app_server_pages(size_t count, size_t per_page)
{
	return count == 0u ? 1u : (count + per_page - 1u) / per_page;
}

static int app_server_distances(struct tag_engine *tag, const struct proto_app_poll *poll, uint8_t *reply,
				size_t cap, uwbloc_time_us now)
{
	struct dist_table *t = &tag->table;
	uint8_t page = poll->page;
	if (page >= app_server_pages(t->count, PROTO_DISTANCES_PER_PAGE))
		return app_server_error(UWBLOC_ERR_RANGE, PROTO_APP_TYPE_POLL, reply, cap);
	size_t first = (size_t)page * PROTO_DISTANCES_PER_PAGE;
	/* What the host's last reply of this page carried is no longer new to it. */
	dist_table_seen(t, first, PROTO_DISTANCES_PER_PAGE, poll->seen_seq);
	struct proto_app_distances msg = {.seq = t->seq, .page = page, .anchor_total = t->count};
	uint64_t newest_ms = t->newest_us == 0u || now < t->newest_us ? UINT16_MAX : (now - t->newest_us) / 1000u;
	msg.newest_age_ms = (uint16_t)(newest_ms > UINT16_MAX ? UINT16_MAX : newest_ms);
	for (size_t k = 0; k < PROTO_DISTANCES_PER_PAGE && first + k < t->count; k++) {
		size_t i = first + k;
		int32_t mm = t->entry[i].value_mm;
		msg.entries[k].distance_mm = (uint16_t)(mm < 0 ? 0 : mm > UINT16_MAX ? UINT16_MAX : mm);
		msg.entries[k].flags = dist_table_flags(t, i, now);
		msg.entries[k].age_ms = (uint8_t)dist_table_age_ms(t, i, now, PROTO_AGE_SATURATION_MS);
	}
	int len = proto_app_distances_encode(&msg, reply, cap);
	if (len > 0) /* FRESH stays until the host says it received this reply (seen_seq) */
		dist_table_reported(t, first, PROTO_DISTANCES_PER_PAGE, msg.seq);
	return len;
}

static int app_server_stats(const struct tag_engine *tag, uint8_t page, uint8_t *reply, size_t cap)
{
	const struct dist_table *t = &tag->table;
	if (page >= app_server_pages(t->count, PROTO_STATS_PER_PAGE))
		return app_server_error(UWBLOC_ERR_RANGE, PROTO_APP_TYPE_POLL, reply, cap);
	struct proto_app_stats msg = {.page = page, .anchor_total = t->count};
	size_t first = (size_t)page * PROTO_STATS_PER_PAGE;
	for (size_t k = 0; k < PROTO_STATS_PER_PAGE && first + k < t->count; k++) {
		const struct dist_entry *e = &t->entry[first + k];
		msg.entries[k].anchor_id = e->anchor_id;
		msg.entries[k].rangings = e->rangings;
		msg.entries[k].failures = e->failures;
		msg.entries[k].corrections = e->corrections;
	}
	return proto_app_stats_encode(&msg, reply, cap);
}

static uint8_t app_server_mode(const struct tag_node *node)
{
	return node != NULL ? node->mode : (uint8_t)PROTO_TAG_MODE_TWR;
}

static int app_server_config(const struct tag_engine *tag, uint8_t mode, uint8_t *reply, size_t cap)
{
	const struct dist_table *t = &tag->table;
	struct proto_app_config msg = {
		.anchor_count = t->count,
		.threshold_mm = t->cfg.threshold_mm,
		.rho_permille = t->cfg.rho_permille,
		.slot_count = tag->tdma.slot_count,
		.slot = tag->tdma.slot,
		.proto_version = PROTO_VERSION,
		.mode = mode,
	};
	for (size_t i = 0; i < t->count; i++)
		msg.anchor_ids[i] = t->entry[i].anchor_id;
	if (msg.anchor_count == 0u) /* the config message needs at least one; report the error */
		return app_server_error(UWBLOC_ERR_STATE, PROTO_APP_TYPE_POLL, reply, cap);
	return proto_app_config_encode(&msg, reply, cap);
}

static int app_server_attitude(const struct attitude_sample *att, uint8_t *reply, size_t cap)
{
	if (att == NULL)
		return app_server_error(UWBLOC_ERR_STATE, PROTO_APP_TYPE_POLL, reply, cap);
	struct proto_app_attitude msg = {
		.seq = att->seq, .t_ms = att->t_ms,
		.roll_deg = att->roll_deg, .pitch_deg = att->pitch_deg, .yaw_deg = att->yaw_deg,
	};
	return proto_app_attitude_encode(&msg, reply, cap);
}

static int app_server_poll(struct tag_engine *tag, struct tag_node *node, const struct attitude_sample *att,
			   const struct proto_app_poll *poll, uint8_t *reply, size_t cap, uwbloc_time_us now)
{
	uint8_t mode = app_server_mode(node);
	switch (poll->what) {
	case PROTO_POLL_KIND_DISTANCES: /* a listening deck's table is frozen: not data to fly on */
		if (mode != PROTO_TAG_MODE_TWR)
			return app_server_error(UWBLOC_ERR_STATE, PROTO_APP_TYPE_POLL, reply, cap);
		return app_server_distances(tag, poll, reply, cap, now);
	case PROTO_POLL_KIND_ATTITUDE:
		return app_server_attitude(att, reply, cap);
	case PROTO_POLL_KIND_STATS:
		return app_server_stats(tag, poll->page, reply, cap);
	case PROTO_POLL_KIND_CONFIG:
		return app_server_config(tag, mode, reply, cap);
	case PROTO_POLL_KIND_TDOA:
		if (mode != PROTO_TAG_MODE_TDOA)
			return app_server_error(UWBLOC_ERR_STATE, PROTO_APP_TYPE_POLL, reply, cap);
		return tdoa_app_page(&node->tdoa.table, poll->page, reply, cap, now);
	default:
		return app_server_error(UWBLOC_ERR_RANGE, PROTO_APP_TYPE_POLL, reply, cap);
	}
}

/* node NULL: a tag that only ranges. */
static int app_server_serve(struct tag_engine *tag, struct tag_node *node, const struct attitude_sample *att,
			    const uint8_t *request, size_t len, uint8_t *reply, size_t cap, uwbloc_time_us now)
{
	if (tag == NULL || request == NULL || reply == NULL)
		return UWBLOC_ERR_ARG;
	int type = proto_app_peek_type(request, len);
	if (type < 0)
		return app_server_error(type, 0u, reply, cap);

	if (type == PROTO_APP_TYPE_POLL) {
		struct proto_app_poll poll;
		int err = proto_app_poll_decode(&poll, request, len);
		if (err < 0)
			return app_server_error(err, (uint8_t)type, reply, cap);
		return app_server_poll(tag, node, att, &poll, reply, cap, now);
	}
	if (type == PROTO_APP_TYPE_CONFIG_SET) {
		struct proto_app_config_set set;
		int err = proto_app_config_set_decode(&set, request, len);
		if (err == UWBLOC_OK) /* all of it or nothing: the slots and the mode are checked first */
			err = tag_engine_check_slots(set.slot, set.slot_count);
		if (err == UWBLOC_OK && node == NULL && set.mode != PROTO_TAG_MODE_TWR)
			err = UWBLOC_ERR_RANGE;
		if (err == UWBLOC_OK)
			err = tag_engine_configure(tag, set.anchor_ids, set.anchor_count,
						   set.threshold_mm, set.rho_permille);
		if (err == UWBLOC_OK)
			err = tag_engine_set_slots(tag, set.slot, set.slot_count);
		if (err == UWBLOC_OK && node != NULL)
			err = tag_node_set_mode(node, set.mode);
		if (err < 0)
			return app_server_error(err, (uint8_t)type, reply, cap);
		return app_server_config(tag, app_server_mode(node), reply, cap);
	}
	return app_server_error(UWBLOC_ERR_TYPE, (uint8_t)type, reply, cap);
}

int app_server_handle(struct tag_engine *tag, const struct attitude_sample *att,
		      const uint8_t *request, size_t len, uint8_t *reply, size_t cap,
		      uwbloc_time_us now)
{
	return app_server_serve(tag, NULL, att, request, len, reply, cap, now);
}

int app_server_handle_node(struct tag_node *node, const struct attitude_sample *att,
			   const uint8_t *request, size_t len, uint8_t *reply, size_t cap,
			   uwbloc_time_us now)
{
	if (node == NULL)
		return UWBLOC_ERR_ARG;
	return app_server_serve(&node->twr, node, att, request, len, reply, cap, now);
}
