/* Generated from protocol/uwbloc.yaml by protocol/generate.py — do not edit. */
/* Link serial: base station <-> host over USB serial: COBS frame of [type][fields][crc16 LE], 0x00 terminated */
#ifndef UWBLOC_PROTO_SERIAL_H
#define UWBLOC_PROTO_SERIAL_H

#include "uwbloc/proto/proto_common.h"

#define PROTO_SERIAL_MAX_SIZE 64 /* largest message the link carries */
#define PROTO_SERIAL_LARGEST_SIZE 24 /* largest message defined */
#define PROTO_SERIAL_HEADER_SIZE 0
#define PROTO_SERIAL_TYPE_OFFSET 0
#define PROTO_SERIAL_TRAILER_SIZE 2 /* crc: crc-ccitt-false, not counted in message sizes */

/* serial_start_localize (22 bytes): host -> base: start anchor self-localization
 *    0   1  type: u8 = 1
 *    1   1  session: u8
 *    2   1  rangings: u8 in 1..255
 *    3   1  anchor_count: u8 in 1..16
 *    4  16  anchor_ids: u8[16]
 *   20   2  pair_timeout_ms: u16 in 1..65535
 */
#define PROTO_SERIAL_START_LOCALIZE_ID 1 /* PROTO_SERIAL_TYPE_START_LOCALIZE */
#define PROTO_SERIAL_START_LOCALIZE_SIZE 22
#define PROTO_SERIAL_START_LOCALIZE_FINGERPRINT 0xda03a30cu
#define PROTO_SERIAL_START_LOCALIZE_CRC_EXTRA 0x76u
#define PROTO_SERIAL_START_LOCALIZE_OFFSET_SESSION 1
#define PROTO_SERIAL_START_LOCALIZE_OFFSET_RANGINGS 2
#define PROTO_SERIAL_START_LOCALIZE_OFFSET_ANCHOR_COUNT 3
#define PROTO_SERIAL_START_LOCALIZE_OFFSET_ANCHOR_IDS 4
#define PROTO_SERIAL_START_LOCALIZE_OFFSET_PAIR_TIMEOUT_MS 20
struct proto_serial_start_localize {
	uint8_t session;
	uint8_t rangings; /* rangings per anchor pair */
	uint8_t anchor_count;
	uint8_t anchor_ids[16]; /* strictly ascending (the token's order); the first anchor_count are used */
	uint16_t pair_timeout_ms; /* give up on a silent anchor after this long */
};

static inline int proto_serial_start_localize_check(const struct proto_serial_start_localize *m)
{
	if (m->rangings < 1)
		return UWBLOC_ERR_RANGE;
	if (m->anchor_count < 1 || m->anchor_count > 16)
		return UWBLOC_ERR_RANGE;
	if (m->pair_timeout_ms < 1)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_SERIAL_START_LOCALIZE_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_serial_start_localize_encode(const struct proto_serial_start_localize *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_SERIAL_START_LOCALIZE_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_serial_start_localize_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 1); /* type */
	proto_put_u8(p + 1, m->session);
	proto_put_u8(p + 2, m->rangings);
	proto_put_u8(p + 3, m->anchor_count);
	for (size_t i = 0; i < 16; i++)
		proto_put_u8(p + 4 + i, m->anchor_ids[i]);
	proto_put_u16(p + 20, m->pair_timeout_ms);
	return PROTO_SERIAL_START_LOCALIZE_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_serial_start_localize_decode(struct proto_serial_start_localize *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_serial_start_localize t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_SERIAL_START_LOCALIZE_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_SERIAL_START_LOCALIZE_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_SERIAL_START_LOCALIZE_SIZE)
		return UWBLOC_ERR_LONG;
	t.session = proto_get_u8(p + 1);
	t.rangings = proto_get_u8(p + 2);
	t.anchor_count = proto_get_u8(p + 3);
	for (size_t i = 0; i < 16; i++)
		t.anchor_ids[i] = proto_get_u8(p + 4 + i);
	t.pair_timeout_ms = proto_get_u16(p + 20);
	if (proto_serial_start_localize_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* serial_status_request (1 byte): host -> base: ask for a status frame
 *    0   1  type: u8 = 2
 */
#define PROTO_SERIAL_STATUS_REQUEST_ID 2 /* PROTO_SERIAL_TYPE_STATUS_REQUEST */
#define PROTO_SERIAL_STATUS_REQUEST_SIZE 1
#define PROTO_SERIAL_STATUS_REQUEST_FINGERPRINT 0x6987d545u
#define PROTO_SERIAL_STATUS_REQUEST_CRC_EXTRA 0x7eu
struct proto_serial_status_request {
	uint8_t unused; /* C11 has no empty structs; ignored */
};

static inline int proto_serial_status_request_check(const struct proto_serial_status_request *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_SERIAL_STATUS_REQUEST_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_serial_status_request_encode(const struct proto_serial_status_request *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_SERIAL_STATUS_REQUEST_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_serial_status_request_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 2); /* type */
	return PROTO_SERIAL_STATUS_REQUEST_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_serial_status_request_decode(struct proto_serial_status_request *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_serial_status_request t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_SERIAL_STATUS_REQUEST_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_SERIAL_STATUS_REQUEST_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_SERIAL_STATUS_REQUEST_SIZE)
		return UWBLOC_ERR_LONG;
	t.unused = 0;
	*m = t;
	return UWBLOC_OK;
}

/* serial_anchor_range (9 bytes): base -> host: one anchor-to-anchor ranging, forwarded
 *    0   1  type: u8 = 129
 *    1   1  session: u8
 *    2   1  initiator: u8
 *    3   1  responder: u8
 *    4   1  index: u8
 *    5   4  distance_mm: i32
 */
#define PROTO_SERIAL_ANCHOR_RANGE_ID 129 /* PROTO_SERIAL_TYPE_ANCHOR_RANGE */
#define PROTO_SERIAL_ANCHOR_RANGE_SIZE 9
#define PROTO_SERIAL_ANCHOR_RANGE_FINGERPRINT 0x99e8f463u
#define PROTO_SERIAL_ANCHOR_RANGE_CRC_EXTRA 0xe6u
#define PROTO_SERIAL_ANCHOR_RANGE_OFFSET_SESSION 1
#define PROTO_SERIAL_ANCHOR_RANGE_OFFSET_INITIATOR 2
#define PROTO_SERIAL_ANCHOR_RANGE_OFFSET_RESPONDER 3
#define PROTO_SERIAL_ANCHOR_RANGE_OFFSET_INDEX 4
#define PROTO_SERIAL_ANCHOR_RANGE_OFFSET_DISTANCE_MM 5
struct proto_serial_anchor_range {
	uint8_t session;
	uint8_t initiator; /* anchor id */
	uint8_t responder; /* anchor id */
	uint8_t index;
	int32_t distance_mm; /* 0 = failed ranging */
};

static inline int proto_serial_anchor_range_check(const struct proto_serial_anchor_range *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_SERIAL_ANCHOR_RANGE_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_serial_anchor_range_encode(const struct proto_serial_anchor_range *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_SERIAL_ANCHOR_RANGE_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_serial_anchor_range_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 129); /* type */
	proto_put_u8(p + 1, m->session);
	proto_put_u8(p + 2, m->initiator);
	proto_put_u8(p + 3, m->responder);
	proto_put_u8(p + 4, m->index);
	proto_put_i32(p + 5, m->distance_mm);
	return PROTO_SERIAL_ANCHOR_RANGE_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_serial_anchor_range_decode(struct proto_serial_anchor_range *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_serial_anchor_range t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_SERIAL_ANCHOR_RANGE_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_SERIAL_ANCHOR_RANGE_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_SERIAL_ANCHOR_RANGE_SIZE)
		return UWBLOC_ERR_LONG;
	t.session = proto_get_u8(p + 1);
	t.initiator = proto_get_u8(p + 2);
	t.responder = proto_get_u8(p + 3);
	t.index = proto_get_u8(p + 4);
	t.distance_mm = proto_get_i32(p + 5);
	*m = t;
	return UWBLOC_OK;
}

/* serial_localize_done (8 bytes): base -> host: an anchor finished its turn (TURN), or the whole sequence is over (COMPLETE, GAVE_UP)
 *    0   1  type: u8 = 130
 *    1   1  session: u8
 *    2   1  anchor: u8
 *    3   2  answered_mask: u16
 *    5   2  missing_mask: u16
 *    7   1  end: u8 (enum localize_end)
 */
#define PROTO_SERIAL_LOCALIZE_DONE_ID 130 /* PROTO_SERIAL_TYPE_LOCALIZE_DONE */
#define PROTO_SERIAL_LOCALIZE_DONE_SIZE 8
#define PROTO_SERIAL_LOCALIZE_DONE_FINGERPRINT 0xc83bbbadu
#define PROTO_SERIAL_LOCALIZE_DONE_CRC_EXTRA 0xe5u
#define PROTO_SERIAL_LOCALIZE_DONE_OFFSET_SESSION 1
#define PROTO_SERIAL_LOCALIZE_DONE_OFFSET_ANCHOR 2
#define PROTO_SERIAL_LOCALIZE_DONE_OFFSET_ANSWERED_MASK 3
#define PROTO_SERIAL_LOCALIZE_DONE_OFFSET_MISSING_MASK 5
#define PROTO_SERIAL_LOCALIZE_DONE_OFFSET_END 7
struct proto_serial_localize_done {
	uint8_t session;
	uint8_t anchor; /* the anchor whose turn ended (COMPLETE: the last holder; GAVE_UP: 0, no anchor) */
	uint16_t answered_mask; /* bit i: the request's anchor_ids[i] answered (final: held the token) */
	uint16_t missing_mask; /* bit i: the request's anchor_ids[i] never answered (final: never held it) */
	uint8_t end;
};

static inline int proto_serial_localize_done_check(const struct proto_serial_localize_done *m)
{
	if (!proto_localize_end_is_valid((int64_t)m->end))
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_SERIAL_LOCALIZE_DONE_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_serial_localize_done_encode(const struct proto_serial_localize_done *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_SERIAL_LOCALIZE_DONE_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_serial_localize_done_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 130); /* type */
	proto_put_u8(p + 1, m->session);
	proto_put_u8(p + 2, m->anchor);
	proto_put_u16(p + 3, m->answered_mask);
	proto_put_u16(p + 5, m->missing_mask);
	proto_put_u8(p + 7, m->end);
	return PROTO_SERIAL_LOCALIZE_DONE_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_serial_localize_done_decode(struct proto_serial_localize_done *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_serial_localize_done t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_SERIAL_LOCALIZE_DONE_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_SERIAL_LOCALIZE_DONE_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_SERIAL_LOCALIZE_DONE_SIZE)
		return UWBLOC_ERR_LONG;
	t.session = proto_get_u8(p + 1);
	t.anchor = proto_get_u8(p + 2);
	t.answered_mask = proto_get_u16(p + 3);
	t.missing_mask = proto_get_u16(p + 5);
	t.end = proto_get_u8(p + 7);
	if (proto_serial_localize_done_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* serial_status (24 bytes): base -> host: health of the base station
 *    0   1  type: u8 = 131
 *    1   1  state: u8 (enum base_state)
 *    2   2  proto_version: u16
 *    4   4  spec_hash: u32
 *    8   4  uptime_ms: u32
 *   12   4  uwb_rx: u32
 *   16   4  uwb_tx: u32
 *   20   4  serial_errors: u32
 */
#define PROTO_SERIAL_STATUS_ID 131 /* PROTO_SERIAL_TYPE_STATUS */
#define PROTO_SERIAL_STATUS_SIZE 24
#define PROTO_SERIAL_STATUS_FINGERPRINT 0x0930bdb7u
#define PROTO_SERIAL_STATUS_CRC_EXTRA 0x33u
#define PROTO_SERIAL_STATUS_OFFSET_STATE 1
#define PROTO_SERIAL_STATUS_OFFSET_PROTO_VERSION 2
#define PROTO_SERIAL_STATUS_OFFSET_SPEC_HASH 4
#define PROTO_SERIAL_STATUS_OFFSET_UPTIME_MS 8
#define PROTO_SERIAL_STATUS_OFFSET_UWB_RX 12
#define PROTO_SERIAL_STATUS_OFFSET_UWB_TX 16
#define PROTO_SERIAL_STATUS_OFFSET_SERIAL_ERRORS 20
struct proto_serial_status {
	uint8_t state;
	uint16_t proto_version;
	uint32_t spec_hash;
	uint32_t uptime_ms;
	uint32_t uwb_rx;
	uint32_t uwb_tx;
	uint32_t serial_errors; /* frames dropped for framing or CRC errors */
};

static inline int proto_serial_status_check(const struct proto_serial_status *m)
{
	if (!proto_base_state_is_valid((int64_t)m->state))
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_SERIAL_STATUS_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_serial_status_encode(const struct proto_serial_status *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_SERIAL_STATUS_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_serial_status_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 131); /* type */
	proto_put_u8(p + 1, m->state);
	proto_put_u16(p + 2, m->proto_version);
	proto_put_u32(p + 4, m->spec_hash);
	proto_put_u32(p + 8, m->uptime_ms);
	proto_put_u32(p + 12, m->uwb_rx);
	proto_put_u32(p + 16, m->uwb_tx);
	proto_put_u32(p + 20, m->serial_errors);
	return PROTO_SERIAL_STATUS_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_serial_status_decode(struct proto_serial_status *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_serial_status t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_SERIAL_STATUS_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_SERIAL_STATUS_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_SERIAL_STATUS_SIZE)
		return UWBLOC_ERR_LONG;
	t.state = proto_get_u8(p + 1);
	t.proto_version = proto_get_u16(p + 2);
	t.spec_hash = proto_get_u32(p + 4);
	t.uptime_ms = proto_get_u32(p + 8);
	t.uwb_rx = proto_get_u32(p + 12);
	t.uwb_tx = proto_get_u32(p + 16);
	t.serial_errors = proto_get_u32(p + 20);
	if (proto_serial_status_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* serial_error (4 bytes): base -> host: a request failed
 *    0   1  type: u8 = 238
 *    1   2  code: i16
 *    3   1  request_type: u8
 */
#define PROTO_SERIAL_ERROR_ID 238 /* PROTO_SERIAL_TYPE_ERROR */
#define PROTO_SERIAL_ERROR_SIZE 4
#define PROTO_SERIAL_ERROR_FINGERPRINT 0x20ff0552u
#define PROTO_SERIAL_ERROR_CRC_EXTRA 0x88u
#define PROTO_SERIAL_ERROR_OFFSET_CODE 1
#define PROTO_SERIAL_ERROR_OFFSET_REQUEST_TYPE 3
struct proto_serial_error {
	int16_t code;
	uint8_t request_type;
};

static inline int proto_serial_error_check(const struct proto_serial_error *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_SERIAL_ERROR_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_serial_error_encode(const struct proto_serial_error *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_SERIAL_ERROR_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_serial_error_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 238); /* type */
	proto_put_i16(p + 1, m->code);
	proto_put_u8(p + 3, m->request_type);
	return PROTO_SERIAL_ERROR_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_serial_error_decode(struct proto_serial_error *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_serial_error t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_SERIAL_ERROR_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_SERIAL_ERROR_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_SERIAL_ERROR_SIZE)
		return UWBLOC_ERR_LONG;
	t.code = proto_get_i16(p + 1);
	t.request_type = proto_get_u8(p + 3);
	*m = t;
	return UWBLOC_OK;
}

/* The type byte of a serial message, or UWBLOC_ERR_SHORT / UWBLOC_ERR_ARG. */
static inline int proto_serial_peek_type(const uint8_t *buf, size_t len)
{
	if (buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	return buf[PROTO_SERIAL_TYPE_OFFSET];
}

/* The encoded size of a serial message type, or UWBLOC_ERR_TYPE. */
static inline int proto_serial_message_size(uint8_t type)
{
	switch (type) {
	case PROTO_SERIAL_START_LOCALIZE_ID:
		return PROTO_SERIAL_START_LOCALIZE_SIZE;
	case PROTO_SERIAL_STATUS_REQUEST_ID:
		return PROTO_SERIAL_STATUS_REQUEST_SIZE;
	case PROTO_SERIAL_ANCHOR_RANGE_ID:
		return PROTO_SERIAL_ANCHOR_RANGE_SIZE;
	case PROTO_SERIAL_LOCALIZE_DONE_ID:
		return PROTO_SERIAL_LOCALIZE_DONE_SIZE;
	case PROTO_SERIAL_STATUS_ID:
		return PROTO_SERIAL_STATUS_SIZE;
	case PROTO_SERIAL_ERROR_ID:
		return PROTO_SERIAL_ERROR_SIZE;
	default:
		return UWBLOC_ERR_TYPE;
	}
}

/* The crc_extra byte of a serial message type, or UWBLOC_ERR_TYPE. */
static inline int proto_serial_crc_extra(uint8_t type)
{
	switch (type) {
	case PROTO_SERIAL_START_LOCALIZE_ID:
		return PROTO_SERIAL_START_LOCALIZE_CRC_EXTRA;
	case PROTO_SERIAL_STATUS_REQUEST_ID:
		return PROTO_SERIAL_STATUS_REQUEST_CRC_EXTRA;
	case PROTO_SERIAL_ANCHOR_RANGE_ID:
		return PROTO_SERIAL_ANCHOR_RANGE_CRC_EXTRA;
	case PROTO_SERIAL_LOCALIZE_DONE_ID:
		return PROTO_SERIAL_LOCALIZE_DONE_CRC_EXTRA;
	case PROTO_SERIAL_STATUS_ID:
		return PROTO_SERIAL_STATUS_CRC_EXTRA;
	case PROTO_SERIAL_ERROR_ID:
		return PROTO_SERIAL_ERROR_CRC_EXTRA;
	default:
		return UWBLOC_ERR_TYPE;
	}
}

#endif
