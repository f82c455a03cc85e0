/* Generated from protocol/uwbloc.yaml by protocol/generate.py — do not edit. */
/* Link uwb: IEEE 802.15.4 data frames between DW1000 radios; the radio appends a 2-byte FCS (CRC-16/KERMIT) */
#ifndef UWBLOC_PROTO_UWB_H
#define UWBLOC_PROTO_UWB_H

#include "uwbloc/proto/proto_common.h"

#define PROTO_UWB_MAX_SIZE 125 /* largest message the link carries */
#define PROTO_UWB_LARGEST_SIZE 89 /* largest message defined */
#define PROTO_UWB_HEADER_SIZE 9
#define PROTO_UWB_TYPE_OFFSET 9
#define PROTO_UWB_TRAILER_SIZE 2 /* fcs: kermit, not counted in message sizes */

/* uwb_ping (16 bytes): tag -> anchor: starts a ranging (tag stamps T1, anchor T2)
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 1
 *   10   1  slot: u8
 *   11   1  slot_count: u8 in 0..16
 *   12   4  phase_us: u32
 */
#define PROTO_UWB_PING_ID 1 /* PROTO_UWB_TYPE_PING */
#define PROTO_UWB_PING_SIZE 16
#define PROTO_UWB_PING_FINGERPRINT 0x95e63134u
#define PROTO_UWB_PING_CRC_EXTRA 0x76u
#define PROTO_UWB_PING_OFFSET_SLOT 10
#define PROTO_UWB_PING_OFFSET_SLOT_COUNT 11
#define PROTO_UWB_PING_OFFSET_PHASE_US 12
struct proto_uwb_ping {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint8_t slot; /* the tag's time slot (below slot_count; 0 without slots) */
	uint8_t slot_count; /* slots of the tag's superframe; 0: no slots (an anchor holding a schedule ignores the PING) */
	uint32_t phase_us; /* where the tag believes this PING's RMARKER falls in the superframe; PHASE_UNKNOWN while it has no schedule */
};

static inline int proto_uwb_ping_check(const struct proto_uwb_ping *m)
{
	if (m->slot_count > 16)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_PING_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_ping_encode(const struct proto_uwb_ping *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_PING_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_ping_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 1); /* type */
	proto_put_u8(p + 10, m->slot);
	proto_put_u8(p + 11, m->slot_count);
	proto_put_u32(p + 12, m->phase_us);
	return PROTO_UWB_PING_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_ping_decode(struct proto_uwb_ping *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_ping t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_PING_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_PING_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_PING_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.slot = proto_get_u8(p + 10);
	t.slot_count = proto_get_u8(p + 11);
	t.phase_us = proto_get_u32(p + 12);
	if (proto_uwb_ping_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* uwb_answer (15 bytes): anchor -> tag (anchor stamps T3, tag T4)
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 2
 *   10   1  slot_count: u8 in 0..16
 *   11   4  phase_us: u32
 */
#define PROTO_UWB_ANSWER_ID 2 /* PROTO_UWB_TYPE_ANSWER */
#define PROTO_UWB_ANSWER_SIZE 15
#define PROTO_UWB_ANSWER_FINGERPRINT 0x049e4950u
#define PROTO_UWB_ANSWER_CRC_EXTRA 0x83u
#define PROTO_UWB_ANSWER_OFFSET_SLOT_COUNT 10
#define PROTO_UWB_ANSWER_OFFSET_PHASE_US 11
struct proto_uwb_answer {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint8_t slot_count; /* slots of the anchor's schedule; 0: the PING had no slots */
	uint32_t phase_us; /* where the PING's RMARKER fell in the anchor's superframe; PHASE_UNKNOWN without slots */
};

static inline int proto_uwb_answer_check(const struct proto_uwb_answer *m)
{
	if (m->slot_count > 16)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_ANSWER_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_answer_encode(const struct proto_uwb_answer *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_ANSWER_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_answer_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 2); /* type */
	proto_put_u8(p + 10, m->slot_count);
	proto_put_u32(p + 11, m->phase_us);
	return PROTO_UWB_ANSWER_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_answer_decode(struct proto_uwb_answer *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_answer t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_ANSWER_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_ANSWER_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_ANSWER_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.slot_count = proto_get_u8(p + 10);
	t.phase_us = proto_get_u32(p + 11);
	if (proto_uwb_answer_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* uwb_final (10 bytes): tag -> anchor (tag stamps T5, anchor T6)
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 3
 */
#define PROTO_UWB_FINAL_ID 3 /* PROTO_UWB_TYPE_FINAL */
#define PROTO_UWB_FINAL_SIZE 10
#define PROTO_UWB_FINAL_FINGERPRINT 0x55b401f1u
#define PROTO_UWB_FINAL_CRC_EXTRA 0x11u
struct proto_uwb_final {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
};

static inline int proto_uwb_final_check(const struct proto_uwb_final *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_FINAL_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_final_encode(const struct proto_uwb_final *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_FINAL_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_final_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 3); /* type */
	return PROTO_UWB_FINAL_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_final_decode(struct proto_uwb_final *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_final t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_FINAL_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_FINAL_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_FINAL_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* uwb_report (26 bytes): anchor -> tag: the anchor's two intervals (seed fig. 2.1b)
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 4
 *   10   8  treply1: u64
 *   18   8  tround2: u64
 */
#define PROTO_UWB_REPORT_ID 4 /* PROTO_UWB_TYPE_REPORT */
#define PROTO_UWB_REPORT_SIZE 26
#define PROTO_UWB_REPORT_FINGERPRINT 0x1e960c26u
#define PROTO_UWB_REPORT_CRC_EXTRA 0xa2u
#define PROTO_UWB_REPORT_OFFSET_TREPLY1 10
#define PROTO_UWB_REPORT_OFFSET_TROUND2 18
struct proto_uwb_report {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint64_t treply1; /* T3 - T2 in ticks (mod 2^40) */
	uint64_t tround2; /* T6 - T3 in ticks (mod 2^40) */
};

static inline int proto_uwb_report_check(const struct proto_uwb_report *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_REPORT_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_report_encode(const struct proto_uwb_report *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_REPORT_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_report_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 4); /* type */
	proto_put_u64(p + 10, m->treply1);
	proto_put_u64(p + 18, m->tround2);
	return PROTO_UWB_REPORT_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_report_decode(struct proto_uwb_report *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_report t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_REPORT_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_REPORT_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_REPORT_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.treply1 = proto_get_u64(p + 10);
	t.tround2 = proto_get_u64(p + 18);
	*m = t;
	return UWBLOC_OK;
}

/* uwb_localize (37 bytes): token: the receiving anchor ranges every other anchor of the list, then passes the token on
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 16
 *   10   1  session: u8
 *   11   1  rangings: u8 in 1..255
 *   12   1  anchor_count: u8 in 1..16
 *   13  16  anchor_ids: u8[16]
 *   29   2  done_mask: u16
 *   31   2  skipped_mask: u16
 *   33   2  base_addr: u16
 *   35   2  pair_timeout_ms: u16 in 1..65535
 */
#define PROTO_UWB_LOCALIZE_ID 16 /* PROTO_UWB_TYPE_LOCALIZE */
#define PROTO_UWB_LOCALIZE_SIZE 37
#define PROTO_UWB_LOCALIZE_FINGERPRINT 0xe7d560b9u
#define PROTO_UWB_LOCALIZE_CRC_EXTRA 0xebu
#define PROTO_UWB_LOCALIZE_OFFSET_SESSION 10
#define PROTO_UWB_LOCALIZE_OFFSET_RANGINGS 11
#define PROTO_UWB_LOCALIZE_OFFSET_ANCHOR_COUNT 12
#define PROTO_UWB_LOCALIZE_OFFSET_ANCHOR_IDS 13
#define PROTO_UWB_LOCALIZE_OFFSET_DONE_MASK 29
#define PROTO_UWB_LOCALIZE_OFFSET_SKIPPED_MASK 31
#define PROTO_UWB_LOCALIZE_OFFSET_BASE_ADDR 33
#define PROTO_UWB_LOCALIZE_OFFSET_PAIR_TIMEOUT_MS 35
struct proto_uwb_localize {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint8_t session;
	uint8_t rangings; /* rangings per anchor pair */
	uint8_t anchor_count;
	uint8_t anchor_ids[16]; /* the anchors taking part, strictly ascending; the first anchor_count are used */
	uint16_t done_mask; /* bit i: anchor_ids[i] already held the token */
	uint16_t skipped_mask; /* bit i: anchor_ids[i] did not take the token (no LOCALIZE_ACK after the retries) */
	uint16_t base_addr; /* where distance reports go, and where the token returns at the end */
	uint16_t pair_timeout_ms; /* give up on a pair after this long without a good ranging (the host's setting) */
};

static inline int proto_uwb_localize_check(const struct proto_uwb_localize *m)
{
	if (m->rangings < 1)
		return UWBLOC_ERR_RANGE;
	if (m->anchor_count < 1 || m->anchor_count > 16)
		return UWBLOC_ERR_RANGE;
	if (m->pair_timeout_ms < 1)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_LOCALIZE_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_localize_encode(const struct proto_uwb_localize *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_LOCALIZE_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_localize_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 16); /* type */
	proto_put_u8(p + 10, m->session);
	proto_put_u8(p + 11, m->rangings);
	proto_put_u8(p + 12, m->anchor_count);
	for (size_t i = 0; i < 16; i++)
		proto_put_u8(p + 13 + i, m->anchor_ids[i]);
	proto_put_u16(p + 29, m->done_mask);
	proto_put_u16(p + 31, m->skipped_mask);
	proto_put_u16(p + 33, m->base_addr);
	proto_put_u16(p + 35, m->pair_timeout_ms);
	return PROTO_UWB_LOCALIZE_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_localize_decode(struct proto_uwb_localize *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_localize t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_LOCALIZE_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_LOCALIZE_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_LOCALIZE_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.session = proto_get_u8(p + 10);
	t.rangings = proto_get_u8(p + 11);
	t.anchor_count = proto_get_u8(p + 12);
	for (size_t i = 0; i < 16; i++)
		t.anchor_ids[i] = proto_get_u8(p + 13 + i);
	t.done_mask = proto_get_u16(p + 29);
	t.skipped_mask = proto_get_u16(p + 31);
	t.base_addr = proto_get_u16(p + 33);
	t.pair_timeout_ms = proto_get_u16(p + 35);
	if (proto_uwb_localize_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* uwb_localize_ack (11 bytes): anchor -> sender of the token: token taken
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 17
 *   10   1  session: u8
 */
#define PROTO_UWB_LOCALIZE_ACK_ID 17 /* PROTO_UWB_TYPE_LOCALIZE_ACK */
#define PROTO_UWB_LOCALIZE_ACK_SIZE 11
#define PROTO_UWB_LOCALIZE_ACK_FINGERPRINT 0xe96cc1f3u
#define PROTO_UWB_LOCALIZE_ACK_CRC_EXTRA 0xb7u
#define PROTO_UWB_LOCALIZE_ACK_OFFSET_SESSION 10
struct proto_uwb_localize_ack {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint8_t session;
};

static inline int proto_uwb_localize_ack_check(const struct proto_uwb_localize_ack *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_LOCALIZE_ACK_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_localize_ack_encode(const struct proto_uwb_localize_ack *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_LOCALIZE_ACK_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_localize_ack_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 17); /* type */
	proto_put_u8(p + 10, m->session);
	return PROTO_UWB_LOCALIZE_ACK_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_localize_ack_decode(struct proto_uwb_localize_ack *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_localize_ack t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_LOCALIZE_ACK_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_LOCALIZE_ACK_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_LOCALIZE_ACK_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.session = proto_get_u8(p + 10);
	*m = t;
	return UWBLOC_OK;
}

/* uwb_anchor_range (18 bytes): anchor -> base station: one anchor-to-anchor ranging
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 18
 *   10   1  session: u8
 *   11   1  initiator: u8
 *   12   1  responder: u8
 *   13   1  index: u8
 *   14   4  distance_mm: i32
 */
#define PROTO_UWB_ANCHOR_RANGE_ID 18 /* PROTO_UWB_TYPE_ANCHOR_RANGE */
#define PROTO_UWB_ANCHOR_RANGE_SIZE 18
#define PROTO_UWB_ANCHOR_RANGE_FINGERPRINT 0x473d39cbu
#define PROTO_UWB_ANCHOR_RANGE_CRC_EXTRA 0x88u
#define PROTO_UWB_ANCHOR_RANGE_OFFSET_SESSION 10
#define PROTO_UWB_ANCHOR_RANGE_OFFSET_INITIATOR 11
#define PROTO_UWB_ANCHOR_RANGE_OFFSET_RESPONDER 12
#define PROTO_UWB_ANCHOR_RANGE_OFFSET_INDEX 13
#define PROTO_UWB_ANCHOR_RANGE_OFFSET_DISTANCE_MM 14
struct proto_uwb_anchor_range {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint8_t session;
	uint8_t initiator; /* anchor id */
	uint8_t responder; /* anchor id */
	uint8_t index; /* ranging number within the pair */
	int32_t distance_mm; /* 0 = failed ranging */
};

static inline int proto_uwb_anchor_range_check(const struct proto_uwb_anchor_range *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_ANCHOR_RANGE_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_anchor_range_encode(const struct proto_uwb_anchor_range *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_ANCHOR_RANGE_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_anchor_range_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 18); /* type */
	proto_put_u8(p + 10, m->session);
	proto_put_u8(p + 11, m->initiator);
	proto_put_u8(p + 12, m->responder);
	proto_put_u8(p + 13, m->index);
	proto_put_i32(p + 14, m->distance_mm);
	return PROTO_UWB_ANCHOR_RANGE_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_anchor_range_decode(struct proto_uwb_anchor_range *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_anchor_range t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_ANCHOR_RANGE_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_ANCHOR_RANGE_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_ANCHOR_RANGE_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.session = proto_get_u8(p + 10);
	t.initiator = proto_get_u8(p + 11);
	t.responder = proto_get_u8(p + 12);
	t.index = proto_get_u8(p + 13);
	t.distance_mm = proto_get_i32(p + 14);
	*m = t;
	return UWBLOC_OK;
}

/* uwb_localize_done (16 bytes): anchor -> base station: this anchor finished its turn
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 19
 *   10   1  session: u8
 *   11   1  anchor: u8
 *   12   2  answered_mask: u16
 *   14   2  missing_mask: u16
 */
#define PROTO_UWB_LOCALIZE_DONE_ID 19 /* PROTO_UWB_TYPE_LOCALIZE_DONE */
#define PROTO_UWB_LOCALIZE_DONE_SIZE 16
#define PROTO_UWB_LOCALIZE_DONE_FINGERPRINT 0xe364012bu
#define PROTO_UWB_LOCALIZE_DONE_CRC_EXTRA 0xadu
#define PROTO_UWB_LOCALIZE_DONE_OFFSET_SESSION 10
#define PROTO_UWB_LOCALIZE_DONE_OFFSET_ANCHOR 11
#define PROTO_UWB_LOCALIZE_DONE_OFFSET_ANSWERED_MASK 12
#define PROTO_UWB_LOCALIZE_DONE_OFFSET_MISSING_MASK 14
struct proto_uwb_localize_done {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint8_t session;
	uint8_t anchor; /* anchor id */
	uint16_t answered_mask; /* bit i: the token's anchor_ids[i] answered at least one ranging */
	uint16_t missing_mask; /* bit i: the token's anchor_ids[i] never answered */
};

static inline int proto_uwb_localize_done_check(const struct proto_uwb_localize_done *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_LOCALIZE_DONE_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_localize_done_encode(const struct proto_uwb_localize_done *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_LOCALIZE_DONE_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_localize_done_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 19); /* type */
	proto_put_u8(p + 10, m->session);
	proto_put_u8(p + 11, m->anchor);
	proto_put_u16(p + 12, m->answered_mask);
	proto_put_u16(p + 14, m->missing_mask);
	return PROTO_UWB_LOCALIZE_DONE_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_localize_done_decode(struct proto_uwb_localize_done *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_localize_done t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_LOCALIZE_DONE_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_LOCALIZE_DONE_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_LOCALIZE_DONE_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.session = proto_get_u8(p + 10);
	t.anchor = proto_get_u8(p + 11);
	t.answered_mask = proto_get_u16(p + 12);
	t.missing_mask = proto_get_u16(p + 14);
	*m = t;
	return UWBLOC_OK;
}

/* uwb_tdoa (89 bytes): anchor -> everyone (dst broadcast, mac seq = this anchor's packet number): one TDoA slot
 *    0   9  hdr: mac_header
 *    9   1  type: u8 = 32
 *   10   1  anchor: u8
 *   11   1  flags: u8 (flags tdoa_flag)
 *   12   1  slot: u8
 *   13   1  slot_count: u8 in 1..255
 *   14   2  slot_us: u16 in 1..65535
 *   16   8  tx_time: u64 in 0..1099511627775
 *   24   1  remote_count: u8 in 0..8
 *   25  64  remotes: tdoa_remote[8]
 */
#define PROTO_UWB_TDOA_ID 32 /* PROTO_UWB_TYPE_TDOA */
#define PROTO_UWB_TDOA_SIZE 89
#define PROTO_UWB_TDOA_FINGERPRINT 0x345aa92cu
#define PROTO_UWB_TDOA_CRC_EXTRA 0xebu
#define PROTO_UWB_TDOA_OFFSET_ANCHOR 10
#define PROTO_UWB_TDOA_OFFSET_FLAGS 11
#define PROTO_UWB_TDOA_OFFSET_SLOT 12
#define PROTO_UWB_TDOA_OFFSET_SLOT_COUNT 13
#define PROTO_UWB_TDOA_OFFSET_SLOT_US 14
#define PROTO_UWB_TDOA_OFFSET_TX_TIME 16
#define PROTO_UWB_TDOA_OFFSET_REMOTE_COUNT 24
#define PROTO_UWB_TDOA_OFFSET_REMOTES 25
struct proto_uwb_tdoa {
	struct proto_mac_header hdr; /* 802.15.4 MAC header with 16-bit addresses and PAN id compression */
	uint8_t anchor; /* anchor id (0-255), independent of the 802.15.4 address */
	uint8_t flags;
	uint8_t slot; /* this anchor's slot in the cycle */
	uint8_t slot_count; /* slots per cycle */
	uint16_t slot_us; /* slot length */
	uint64_t tx_time; /* transmit time (RMARKER) of this packet, 40-bit clock of the anchor */
	uint8_t remote_count; /* entries of remotes in use, most recently heard first */
	struct proto_tdoa_remote remotes[8];
};

static inline int proto_uwb_tdoa_check(const struct proto_uwb_tdoa *m)
{
	if (((uint64_t)m->flags & ~(uint64_t)PROTO_TDOA_FLAG_ALL) != 0u)
		return UWBLOC_ERR_RANGE;
	if (m->slot_count < 1)
		return UWBLOC_ERR_RANGE;
	if (m->slot_us < 1)
		return UWBLOC_ERR_RANGE;
	if (m->tx_time > 1099511627775ULL)
		return UWBLOC_ERR_RANGE;
	if (m->remote_count > 8)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_UWB_TDOA_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_uwb_tdoa_encode(const struct proto_uwb_tdoa *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_UWB_TDOA_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_uwb_tdoa_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_mac_header_put(&m->hdr, p + 0);
	proto_put_u8(p + 9, 32); /* type */
	proto_put_u8(p + 10, m->anchor);
	proto_put_u8(p + 11, m->flags);
	proto_put_u8(p + 12, m->slot);
	proto_put_u8(p + 13, m->slot_count);
	proto_put_u16(p + 14, m->slot_us);
	proto_put_u64(p + 16, m->tx_time);
	proto_put_u8(p + 24, m->remote_count);
	for (size_t i = 0; i < 8; i++)
		proto_tdoa_remote_put(&m->remotes[i], p + 25 + i * 8);
	return PROTO_UWB_TDOA_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_uwb_tdoa_decode(struct proto_uwb_tdoa *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_uwb_tdoa t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 9) != PROTO_UWB_TDOA_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_UWB_TDOA_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_UWB_TDOA_SIZE)
		return UWBLOC_ERR_LONG;
	if (proto_mac_header_get(&t.hdr, p + 0) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	t.anchor = proto_get_u8(p + 10);
	t.flags = proto_get_u8(p + 11);
	t.slot = proto_get_u8(p + 12);
	t.slot_count = proto_get_u8(p + 13);
	t.slot_us = proto_get_u16(p + 14);
	t.tx_time = proto_get_u64(p + 16);
	t.remote_count = proto_get_u8(p + 24);
	for (size_t i = 0; i < 8; i++)
		if (proto_tdoa_remote_get(&t.remotes[i], p + 25 + i * 8) != UWBLOC_OK)
			return UWBLOC_ERR_RANGE;
	if (proto_uwb_tdoa_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* The type byte of a uwb message, or UWBLOC_ERR_SHORT / UWBLOC_ERR_ARG. */
static inline int proto_uwb_peek_type(const uint8_t *buf, size_t len)
{
	if (buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 10)
		return UWBLOC_ERR_SHORT;
	return buf[PROTO_UWB_TYPE_OFFSET];
}

/* The mac_header of a uwb frame: 0, or UWBLOC_ERR_ARG / _SHORT / _RANGE. */
static inline int proto_uwb_peek_header(struct proto_mac_header *h, const uint8_t *buf, size_t len)
{
	struct proto_mac_header t;
	if (h == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < PROTO_MAC_HEADER_SIZE)
		return UWBLOC_ERR_SHORT;
	if (proto_mac_header_get(&t, buf) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*h = t;
	return UWBLOC_OK;
}

/* The encoded size of a uwb message type, or UWBLOC_ERR_TYPE. */
static inline int proto_uwb_message_size(uint8_t type)
{
	switch (type) {
	case PROTO_UWB_PING_ID:
		return PROTO_UWB_PING_SIZE;
	case PROTO_UWB_ANSWER_ID:
		return PROTO_UWB_ANSWER_SIZE;
	case PROTO_UWB_FINAL_ID:
		return PROTO_UWB_FINAL_SIZE;
	case PROTO_UWB_REPORT_ID:
		return PROTO_UWB_REPORT_SIZE;
	case PROTO_UWB_LOCALIZE_ID:
		return PROTO_UWB_LOCALIZE_SIZE;
	case PROTO_UWB_LOCALIZE_ACK_ID:
		return PROTO_UWB_LOCALIZE_ACK_SIZE;
	case PROTO_UWB_ANCHOR_RANGE_ID:
		return PROTO_UWB_ANCHOR_RANGE_SIZE;
	case PROTO_UWB_LOCALIZE_DONE_ID:
		return PROTO_UWB_LOCALIZE_DONE_SIZE;
	case PROTO_UWB_TDOA_ID:
		return PROTO_UWB_TDOA_SIZE;
	default:
		return UWBLOC_ERR_TYPE;
	}
}

/* The crc_extra byte of a uwb message type, or UWBLOC_ERR_TYPE. */
static inline int proto_uwb_crc_extra(uint8_t type)
{
	switch (type) {
	case PROTO_UWB_PING_ID:
		return PROTO_UWB_PING_CRC_EXTRA;
	case PROTO_UWB_ANSWER_ID:
		return PROTO_UWB_ANSWER_CRC_EXTRA;
	case PROTO_UWB_FINAL_ID:
		return PROTO_UWB_FINAL_CRC_EXTRA;
	case PROTO_UWB_REPORT_ID:
		return PROTO_UWB_REPORT_CRC_EXTRA;
	case PROTO_UWB_LOCALIZE_ID:
		return PROTO_UWB_LOCALIZE_CRC_EXTRA;
	case PROTO_UWB_LOCALIZE_ACK_ID:
		return PROTO_UWB_LOCALIZE_ACK_CRC_EXTRA;
	case PROTO_UWB_ANCHOR_RANGE_ID:
		return PROTO_UWB_ANCHOR_RANGE_CRC_EXTRA;
	case PROTO_UWB_LOCALIZE_DONE_ID:
		return PROTO_UWB_LOCALIZE_DONE_CRC_EXTRA;
	case PROTO_UWB_TDOA_ID:
		return PROTO_UWB_TDOA_CRC_EXTRA;
	default:
		return UWBLOC_ERR_TYPE;
	}
}

#endif
