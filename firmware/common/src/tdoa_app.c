/* TDoA pages for the host: the latched means of the fresh pairs, four per 30-byte reply. */
#include "uwbloc/tdoa_app.h"

#include "uwbloc/proto/proto_app.h"

static int tdoa_app_error(int code, uint8_t request_type, uint8_t *reply, size_t cap)
{
	struct proto_app_error err = {.code = (int16_t)code, .request_type = request_type};
	return proto_app_error_encode(&err, reply, cap);
}

static uint8_t tdoa_app_sat_u8(uint64_t v)
{
	return (uint8_t)(v > UINT8_MAX ? UINT8_MAX : v);
}

int tdoa_app_page(struct tdoa_table *t, uint8_t page, uint8_t *reply, size_t cap, uwbloc_time_us now)
{
	if (t == NULL || reply == NULL)
		return UWBLOC_ERR_ARG;
	if (page == 0u)
		tdoa_table_latch(t, now);
	size_t first = (size_t)page * PROTO_TDOA_PER_PAGE;
	if (page > 0u && first >= t->fresh_count)
		return tdoa_app_error(UWBLOC_ERR_RANGE, PROTO_APP_TYPE_POLL, reply, cap);
	struct proto_app_tdoa msg = {.latch = t->latch_seq, .page = page, .fresh_total = t->fresh_count};
	for (size_t k = 0; k < PROTO_TDOA_PER_PAGE && first + k < t->fresh_count; k++) {
		const struct tdoa_pair *p = &t->pair[t->fresh[first + k]];
		int32_t um = p->latched_um;
		int32_t mm = (um >= 0 ? um + 500 : um - 500) / 1000;
		struct proto_tdoa_entry *e = &msg.entries[k];
		e->anchor_a = p->a;
		e->anchor_b = p->b;
		e->tdoa_mm = (int16_t)(mm > INT16_MAX ? INT16_MAX : mm < -INT16_MAX ? -INT16_MAX : mm);
		e->count = tdoa_app_sat_u8(p->latched_count);
		e->age_ms = tdoa_app_sat_u8(now > p->latched_t_us ? (now - p->latched_t_us) / 1000u : 0u);
	}
	return proto_app_tdoa_encode(&msg, reply, cap);
}

int tdoa_app_handle(struct tdoa_table *t, const uint8_t *request, size_t len, uint8_t *reply, size_t cap,
		    uwbloc_time_us now)
{
	if (t == NULL || request == NULL || reply == NULL)
		return UWBLOC_ERR_ARG;
	int type = proto_app_peek_type(request, len);
	if (type < 0)
		return tdoa_app_error(type, 0u, reply, cap);
	if (type != PROTO_APP_TYPE_POLL)
		return tdoa_app_error(UWBLOC_ERR_TYPE, (uint8_t)type, reply, cap);
	struct proto_app_poll poll;
	int err = proto_app_poll_decode(&poll, request, len);
	if (err < 0)
		return tdoa_app_error(err, (uint8_t)type, reply, cap);
	if (poll.what != PROTO_POLL_KIND_TDOA)
		return tdoa_app_error(UWBLOC_ERR_RANGE, (uint8_t)type, reply, cap);
	return tdoa_app_page(t, poll.page, reply, cap, now);
}
