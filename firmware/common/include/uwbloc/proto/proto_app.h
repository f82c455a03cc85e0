/* Generated from protocol/uwbloc.yaml by protocol/generate.py — do not edit. */
/* Link app: Crazyradio app channel (CRTP port 13, channel 2): at most 30 data bytes per packet */
#ifndef UWBLOC_PROTO_APP_H
#define UWBLOC_PROTO_APP_H

#include "uwbloc/proto/proto_common.h"

#define PROTO_APP_MAX_SIZE 30 /* largest message the link carries */
#define PROTO_APP_LARGEST_SIZE 30 /* largest message defined */
#define PROTO_APP_HEADER_SIZE 0
#define PROTO_APP_TYPE_OFFSET 0

/* app_poll (4 bytes): host -> Crazyflie: ask for one reply
 *    0   1  type: u8 = 1
 *    1   1  what: u8 (enum poll_kind)
 *    2   1  page: u8
 *    3   1  seen_seq: u8
 */
#define PROTO_APP_POLL_ID 1 /* PROTO_APP_TYPE_POLL */
#define PROTO_APP_POLL_SIZE 4
#define PROTO_APP_POLL_FINGERPRINT 0x5ce577c0u
#define PROTO_APP_POLL_CRC_EXTRA 0x0eu
#define PROTO_APP_POLL_OFFSET_WHAT 1
#define PROTO_APP_POLL_OFFSET_PAGE 2
#define PROTO_APP_POLL_OFFSET_SEEN_SEQ 3
struct proto_app_poll {
	uint8_t what;
	uint8_t page; /* page of a paged reply (distances, stats) */
	uint8_t seen_seq; /* distances: seq of the last reply of this page the host received; FRESH clears only for readings that reply carried */
};

static inline int proto_app_poll_check(const struct proto_app_poll *m)
{
	if (!proto_poll_kind_is_valid((int64_t)m->what))
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_POLL_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_poll_encode(const struct proto_app_poll *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_POLL_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_poll_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 1); /* type */
	proto_put_u8(p + 1, m->what);
	proto_put_u8(p + 2, m->page);
	proto_put_u8(p + 3, m->seen_seq);
	return PROTO_APP_POLL_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_poll_decode(struct proto_app_poll *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_poll t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_POLL_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_POLL_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_POLL_SIZE)
		return UWBLOC_ERR_LONG;
	t.what = proto_get_u8(p + 1);
	t.page = proto_get_u8(p + 2);
	t.seen_seq = proto_get_u8(p + 3);
	if (proto_app_poll_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* app_distances (30 bytes): Crazyflie -> host: one page of the onboard distance table
 *    0   1  type: u8 = 129
 *    1   1  seq: u8
 *    2   1  page: u8
 *    3   1  anchor_total: u8 in 0..16
 *    4   2  newest_age_ms: u16
 *    6  24  entries: distance_entry[6]
 */
#define PROTO_APP_DISTANCES_ID 129 /* PROTO_APP_TYPE_DISTANCES */
#define PROTO_APP_DISTANCES_SIZE 30
#define PROTO_APP_DISTANCES_FINGERPRINT 0xa7bbe18cu
#define PROTO_APP_DISTANCES_CRC_EXTRA 0x71u
#define PROTO_APP_DISTANCES_OFFSET_SEQ 1
#define PROTO_APP_DISTANCES_OFFSET_PAGE 2
#define PROTO_APP_DISTANCES_OFFSET_ANCHOR_TOTAL 3
#define PROTO_APP_DISTANCES_OFFSET_NEWEST_AGE_MS 4
#define PROTO_APP_DISTANCES_OFFSET_ENTRIES 6
struct proto_app_distances {
	uint8_t seq; /* counts completed rangings (mod 256): unchanged means no new data */
	uint8_t page;
	uint8_t anchor_total; /* anchors configured; pages = ceil(total / DISTANCES_PER_PAGE) */
	uint16_t newest_age_ms; /* age of the newest reading in the table, saturating */
	struct proto_distance_entry entries[6]; /* the anchors of this page, in configured order */
};

static inline int proto_app_distances_check(const struct proto_app_distances *m)
{
	if (m->anchor_total > 16)
		return UWBLOC_ERR_RANGE;
	for (size_t i = 0; i < 6; i++)
		if (proto_distance_entry_check(&m->entries[i]) != UWBLOC_OK)
			return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_DISTANCES_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_distances_encode(const struct proto_app_distances *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_DISTANCES_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_distances_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 129); /* type */
	proto_put_u8(p + 1, m->seq);
	proto_put_u8(p + 2, m->page);
	proto_put_u8(p + 3, m->anchor_total);
	proto_put_u16(p + 4, m->newest_age_ms);
	for (size_t i = 0; i < 6; i++)
		proto_distance_entry_put(&m->entries[i], p + 6 + i * 4);
	return PROTO_APP_DISTANCES_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_distances_decode(struct proto_app_distances *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_distances t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_DISTANCES_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_DISTANCES_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_DISTANCES_SIZE)
		return UWBLOC_ERR_LONG;
	t.seq = proto_get_u8(p + 1);
	t.page = proto_get_u8(p + 2);
	t.anchor_total = proto_get_u8(p + 3);
	t.newest_age_ms = proto_get_u16(p + 4);
	for (size_t i = 0; i < 6; i++)
		if (proto_distance_entry_get(&t.entries[i], p + 6 + i * 4) != UWBLOC_OK)
			return UWBLOC_ERR_RANGE;
	if (proto_app_distances_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* app_attitude (19 bytes): Crazyflie -> host: onboard attitude estimate (seed 5.2.2: pitch sign inverted onboard)
 *    0   1  type: u8 = 130
 *    1   2  seq: u16
 *    3   4  t_ms: u32
 *    7   4  roll_deg: f32
 *   11   4  pitch_deg: f32
 *   15   4  yaw_deg: f32
 */
#define PROTO_APP_ATTITUDE_ID 130 /* PROTO_APP_TYPE_ATTITUDE */
#define PROTO_APP_ATTITUDE_SIZE 19
#define PROTO_APP_ATTITUDE_FINGERPRINT 0x82003676u
#define PROTO_APP_ATTITUDE_CRC_EXTRA 0xc2u
#define PROTO_APP_ATTITUDE_OFFSET_SEQ 1
#define PROTO_APP_ATTITUDE_OFFSET_T_MS 3
#define PROTO_APP_ATTITUDE_OFFSET_ROLL_DEG 7
#define PROTO_APP_ATTITUDE_OFFSET_PITCH_DEG 11
#define PROTO_APP_ATTITUDE_OFFSET_YAW_DEG 15
struct proto_app_attitude {
	uint16_t seq;
	uint32_t t_ms; /* onboard time of the estimate */
	float roll_deg;
	float pitch_deg;
	float yaw_deg;
};

static inline int proto_app_attitude_check(const struct proto_app_attitude *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_ATTITUDE_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_attitude_encode(const struct proto_app_attitude *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_ATTITUDE_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_attitude_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 130); /* type */
	proto_put_u16(p + 1, m->seq);
	proto_put_u32(p + 3, m->t_ms);
	proto_put_f32(p + 7, m->roll_deg);
	proto_put_f32(p + 11, m->pitch_deg);
	proto_put_f32(p + 15, m->yaw_deg);
	return PROTO_APP_ATTITUDE_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_attitude_decode(struct proto_app_attitude *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_attitude t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_ATTITUDE_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_ATTITUDE_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_ATTITUDE_SIZE)
		return UWBLOC_ERR_LONG;
	t.seq = proto_get_u16(p + 1);
	t.t_ms = proto_get_u32(p + 3);
	t.roll_deg = proto_get_f32(p + 7);
	t.pitch_deg = proto_get_f32(p + 11);
	t.yaw_deg = proto_get_f32(p + 15);
	*m = t;
	return UWBLOC_OK;
}

/* app_stats (29 bytes): Crazyflie -> host: ranging statistics, two anchors per page
 *    0   1  type: u8 = 131
 *    1   1  page: u8
 *    2   1  anchor_total: u8 in 0..16
 *    3  26  entries: stats_entry[2]
 */
#define PROTO_APP_STATS_ID 131 /* PROTO_APP_TYPE_STATS */
#define PROTO_APP_STATS_SIZE 29
#define PROTO_APP_STATS_FINGERPRINT 0xace3500fu
#define PROTO_APP_STATS_CRC_EXTRA 0x10u
#define PROTO_APP_STATS_OFFSET_PAGE 1
#define PROTO_APP_STATS_OFFSET_ANCHOR_TOTAL 2
#define PROTO_APP_STATS_OFFSET_ENTRIES 3
struct proto_app_stats {
	uint8_t page;
	uint8_t anchor_total;
	struct proto_stats_entry entries[2];
};

static inline int proto_app_stats_check(const struct proto_app_stats *m)
{
	if (m->anchor_total > 16)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_STATS_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_stats_encode(const struct proto_app_stats *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_STATS_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_stats_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 131); /* type */
	proto_put_u8(p + 1, m->page);
	proto_put_u8(p + 2, m->anchor_total);
	for (size_t i = 0; i < 2; i++)
		proto_stats_entry_put(&m->entries[i], p + 3 + i * 13);
	return PROTO_APP_STATS_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_stats_decode(struct proto_app_stats *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_stats t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_STATS_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_STATS_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_STATS_SIZE)
		return UWBLOC_ERR_LONG;
	t.page = proto_get_u8(p + 1);
	t.anchor_total = proto_get_u8(p + 2);
	for (size_t i = 0; i < 2; i++)
		if (proto_stats_entry_get(&t.entries[i], p + 3 + i * 13) != UWBLOC_OK)
			return UWBLOC_ERR_RANGE;
	if (proto_app_stats_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* app_config_set (27 bytes): host -> Crazyflie: anchors to range, the onboard eq. 5.2 settings, the time slot and the mode (TWR or TDoA); answered by app_config
 *    0   1  type: u8 = 2
 *    1   1  anchor_count: u8 in 1..16
 *    2  16  anchor_ids: u8[16]
 *   18   2  threshold_mm: u16
 *   20   2  rho_permille: u16 in 0..1000
 *   22   1  slot_count: u8 in 0..16
 *   23   1  slot: u8
 *   24   2  proto_version: u16
 *   26   1  mode: u8 (enum tag_mode)
 */
#define PROTO_APP_CONFIG_SET_ID 2 /* PROTO_APP_TYPE_CONFIG_SET */
#define PROTO_APP_CONFIG_SET_SIZE 27
#define PROTO_APP_CONFIG_SET_FINGERPRINT 0x68353798u
#define PROTO_APP_CONFIG_SET_CRC_EXTRA 0xf2u
#define PROTO_APP_CONFIG_SET_OFFSET_ANCHOR_COUNT 1
#define PROTO_APP_CONFIG_SET_OFFSET_ANCHOR_IDS 2
#define PROTO_APP_CONFIG_SET_OFFSET_THRESHOLD_MM 18
#define PROTO_APP_CONFIG_SET_OFFSET_RHO_PERMILLE 20
#define PROTO_APP_CONFIG_SET_OFFSET_SLOT_COUNT 22
#define PROTO_APP_CONFIG_SET_OFFSET_SLOT 23
#define PROTO_APP_CONFIG_SET_OFFSET_PROTO_VERSION 24
#define PROTO_APP_CONFIG_SET_OFFSET_MODE 26
struct proto_app_config_set {
	uint8_t anchor_count;
	uint8_t anchor_ids[16]; /* anchor ids 0-255 in ranging order, no repeats; the first anchor_count are used */
	uint16_t threshold_mm; /* eq. 5.2 delta-d; 0 disables the onboard correction */
	uint16_t rho_permille; /* eq. 5.2 rho in 1/1000 */
	uint8_t slot_count; /* TWR time slots of the room; 0: no slots */
	uint8_t slot; /* this Crazyflie's slot, below slot_count (0 without slots); config_set: SLOT_AUTO takes it from the radio address */
	uint16_t proto_version; /* spec version of the sender */
	uint8_t mode; /* TWR: range the anchors (distances pages); TDOA: listen (TDoA pages); the anchors, eq. 5.2 and slot settings are kept for TWR either way */
};

static inline int proto_app_config_set_check(const struct proto_app_config_set *m)
{
	if (m->anchor_count < 1 || m->anchor_count > 16)
		return UWBLOC_ERR_RANGE;
	if (m->rho_permille > 1000)
		return UWBLOC_ERR_RANGE;
	if (m->slot_count > 16)
		return UWBLOC_ERR_RANGE;
	if (!proto_tag_mode_is_valid((int64_t)m->mode))
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_CONFIG_SET_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_config_set_encode(const struct proto_app_config_set *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_CONFIG_SET_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_config_set_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 2); /* type */
	proto_put_u8(p + 1, m->anchor_count);
	for (size_t i = 0; i < 16; i++)
		proto_put_u8(p + 2 + i, m->anchor_ids[i]);
	proto_put_u16(p + 18, m->threshold_mm);
	proto_put_u16(p + 20, m->rho_permille);
	proto_put_u8(p + 22, m->slot_count);
	proto_put_u8(p + 23, m->slot);
	proto_put_u16(p + 24, m->proto_version);
	proto_put_u8(p + 26, m->mode);
	return PROTO_APP_CONFIG_SET_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_config_set_decode(struct proto_app_config_set *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_config_set t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_CONFIG_SET_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_CONFIG_SET_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_CONFIG_SET_SIZE)
		return UWBLOC_ERR_LONG;
	t.anchor_count = proto_get_u8(p + 1);
	for (size_t i = 0; i < 16; i++)
		t.anchor_ids[i] = proto_get_u8(p + 2 + i);
	t.threshold_mm = proto_get_u16(p + 18);
	t.rho_permille = proto_get_u16(p + 20);
	t.slot_count = proto_get_u8(p + 22);
	t.slot = proto_get_u8(p + 23);
	t.proto_version = proto_get_u16(p + 24);
	t.mode = proto_get_u8(p + 26);
	if (proto_app_config_set_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* app_config (27 bytes): Crazyflie -> host: the configuration in force
 *    0   1  type: u8 = 132
 *    1   1  anchor_count: u8 in 1..16
 *    2  16  anchor_ids: u8[16]
 *   18   2  threshold_mm: u16
 *   20   2  rho_permille: u16 in 0..1000
 *   22   1  slot_count: u8 in 0..16
 *   23   1  slot: u8
 *   24   2  proto_version: u16
 *   26   1  mode: u8 (enum tag_mode)
 */
#define PROTO_APP_CONFIG_ID 132 /* PROTO_APP_TYPE_CONFIG */
#define PROTO_APP_CONFIG_SIZE 27
#define PROTO_APP_CONFIG_FINGERPRINT 0xc51f041cu
#define PROTO_APP_CONFIG_CRC_EXTRA 0xc2u
#define PROTO_APP_CONFIG_OFFSET_ANCHOR_COUNT 1
#define PROTO_APP_CONFIG_OFFSET_ANCHOR_IDS 2
#define PROTO_APP_CONFIG_OFFSET_THRESHOLD_MM 18
#define PROTO_APP_CONFIG_OFFSET_RHO_PERMILLE 20
#define PROTO_APP_CONFIG_OFFSET_SLOT_COUNT 22
#define PROTO_APP_CONFIG_OFFSET_SLOT 23
#define PROTO_APP_CONFIG_OFFSET_PROTO_VERSION 24
#define PROTO_APP_CONFIG_OFFSET_MODE 26
struct proto_app_config {
	uint8_t anchor_count;
	uint8_t anchor_ids[16]; /* anchor ids 0-255 in ranging order, no repeats; the first anchor_count are used */
	uint16_t threshold_mm; /* eq. 5.2 delta-d; 0 disables the onboard correction */
	uint16_t rho_permille; /* eq. 5.2 rho in 1/1000 */
	uint8_t slot_count; /* TWR time slots of the room; 0: no slots */
	uint8_t slot; /* this Crazyflie's slot, below slot_count (0 without slots); config_set: SLOT_AUTO takes it from the radio address */
	uint16_t proto_version; /* spec version of the sender */
	uint8_t mode; /* TWR: range the anchors (distances pages); TDOA: listen (TDoA pages); the anchors, eq. 5.2 and slot settings are kept for TWR either way */
};

static inline int proto_app_config_check(const struct proto_app_config *m)
{
	if (m->anchor_count < 1 || m->anchor_count > 16)
		return UWBLOC_ERR_RANGE;
	if (m->rho_permille > 1000)
		return UWBLOC_ERR_RANGE;
	if (m->slot_count > 16)
		return UWBLOC_ERR_RANGE;
	if (!proto_tag_mode_is_valid((int64_t)m->mode))
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_CONFIG_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_config_encode(const struct proto_app_config *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_CONFIG_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_config_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 132); /* type */
	proto_put_u8(p + 1, m->anchor_count);
	for (size_t i = 0; i < 16; i++)
		proto_put_u8(p + 2 + i, m->anchor_ids[i]);
	proto_put_u16(p + 18, m->threshold_mm);
	proto_put_u16(p + 20, m->rho_permille);
	proto_put_u8(p + 22, m->slot_count);
	proto_put_u8(p + 23, m->slot);
	proto_put_u16(p + 24, m->proto_version);
	proto_put_u8(p + 26, m->mode);
	return PROTO_APP_CONFIG_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_config_decode(struct proto_app_config *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_config t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_CONFIG_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_CONFIG_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_CONFIG_SIZE)
		return UWBLOC_ERR_LONG;
	t.anchor_count = proto_get_u8(p + 1);
	for (size_t i = 0; i < 16; i++)
		t.anchor_ids[i] = proto_get_u8(p + 2 + i);
	t.threshold_mm = proto_get_u16(p + 18);
	t.rho_permille = proto_get_u16(p + 20);
	t.slot_count = proto_get_u8(p + 22);
	t.slot = proto_get_u8(p + 23);
	t.proto_version = proto_get_u16(p + 24);
	t.mode = proto_get_u8(p + 26);
	if (proto_app_config_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* app_tdoa (28 bytes): Crazyflie -> host: one page of the latched TDoA table; a poll of page 0 latches it
 *    0   1  type: u8 = 133
 *    1   1  latch: u8
 *    2   1  page: u8
 *    3   1  fresh_total: u8 in 0..16
 *    4  24  entries: tdoa_entry[4]
 */
#define PROTO_APP_TDOA_ID 133 /* PROTO_APP_TYPE_TDOA */
#define PROTO_APP_TDOA_SIZE 28
#define PROTO_APP_TDOA_FINGERPRINT 0xf852809du
#define PROTO_APP_TDOA_CRC_EXTRA 0xb7u
#define PROTO_APP_TDOA_OFFSET_LATCH 1
#define PROTO_APP_TDOA_OFFSET_PAGE 2
#define PROTO_APP_TDOA_OFFSET_FRESH_TOTAL 3
#define PROTO_APP_TDOA_OFFSET_ENTRIES 4
struct proto_app_tdoa {
	uint8_t latch; /* counts latches (mod 256): every page of one latch has the same value */
	uint8_t page;
	uint8_t fresh_total; /* pairs with new measurements in this latch; pages = ceil(total / 4) */
	struct proto_tdoa_entry entries[4]; /* fresh pairs page*4 .. page*4+3 of the latch */
};

static inline int proto_app_tdoa_check(const struct proto_app_tdoa *m)
{
	if (m->fresh_total > 16)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_TDOA_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_tdoa_encode(const struct proto_app_tdoa *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_TDOA_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_tdoa_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 133); /* type */
	proto_put_u8(p + 1, m->latch);
	proto_put_u8(p + 2, m->page);
	proto_put_u8(p + 3, m->fresh_total);
	for (size_t i = 0; i < 4; i++)
		proto_tdoa_entry_put(&m->entries[i], p + 4 + i * 6);
	return PROTO_APP_TDOA_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_tdoa_decode(struct proto_app_tdoa *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_tdoa t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_TDOA_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_TDOA_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_TDOA_SIZE)
		return UWBLOC_ERR_LONG;
	t.latch = proto_get_u8(p + 1);
	t.page = proto_get_u8(p + 2);
	t.fresh_total = proto_get_u8(p + 3);
	for (size_t i = 0; i < 4; i++)
		if (proto_tdoa_entry_get(&t.entries[i], p + 4 + i * 6) != UWBLOC_OK)
			return UWBLOC_ERR_RANGE;
	if (proto_app_tdoa_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*m = t;
	return UWBLOC_OK;
}

/* app_error (4 bytes): Crazyflie -> host: a request was refused
 *    0   1  type: u8 = 238
 *    1   2  code: i16
 *    3   1  request_type: u8
 */
#define PROTO_APP_ERROR_ID 238 /* PROTO_APP_TYPE_ERROR */
#define PROTO_APP_ERROR_SIZE 4
#define PROTO_APP_ERROR_FINGERPRINT 0x6c073282u
#define PROTO_APP_ERROR_CRC_EXTRA 0xdbu
#define PROTO_APP_ERROR_OFFSET_CODE 1
#define PROTO_APP_ERROR_OFFSET_REQUEST_TYPE 3
struct proto_app_error {
	int16_t code; /* an `errors` code */
	uint8_t request_type;
};

static inline int proto_app_error_check(const struct proto_app_error *m)
{
	(void)m;
	return UWBLOC_OK;
}

/* Returns PROTO_APP_ERROR_SIZE, or UWBLOC_ERR_ARG, UWBLOC_ERR_NOSPACE, UWBLOC_ERR_RANGE (nothing written). */
static inline int proto_app_error_encode(const struct proto_app_error *m, uint8_t *buf, size_t cap)
{
	uint8_t *p = buf;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (cap < PROTO_APP_ERROR_SIZE)
		return UWBLOC_ERR_NOSPACE;
	if (proto_app_error_check(m) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	proto_put_u8(p + 0, 238); /* type */
	proto_put_i16(p + 1, m->code);
	proto_put_u8(p + 3, m->request_type);
	return PROTO_APP_ERROR_SIZE;
}

/* Returns 0, or UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_LONG,
 * UWBLOC_ERR_RANGE (checked in that order; *m is written only on success). */
static inline int proto_app_error_decode(struct proto_app_error *m, const uint8_t *buf, size_t len)
{
	const uint8_t *p = buf;
	struct proto_app_error t;
	if (m == NULL || buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	if (proto_get_u8(p + 0) != PROTO_APP_ERROR_ID)
		return UWBLOC_ERR_TYPE;
	if (len < PROTO_APP_ERROR_SIZE)
		return UWBLOC_ERR_SHORT;
	if (len > PROTO_APP_ERROR_SIZE)
		return UWBLOC_ERR_LONG;
	t.code = proto_get_i16(p + 1);
	t.request_type = proto_get_u8(p + 3);
	*m = t;
	return UWBLOC_OK;
}

/* The type byte of a app message, or UWBLOC_ERR_SHORT / UWBLOC_ERR_ARG. */
static inline int proto_app_peek_type(const uint8_t *buf, size_t len)
{
	if (buf == NULL)
		return UWBLOC_ERR_ARG;
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	return buf[PROTO_APP_TYPE_OFFSET];
}

/* The encoded size of a app message type, or UWBLOC_ERR_TYPE. */
static inline int proto_app_message_size(uint8_t type)
{
	switch (type) {
	case PROTO_APP_POLL_ID:
		return PROTO_APP_POLL_SIZE;
	case PROTO_APP_DISTANCES_ID:
		return PROTO_APP_DISTANCES_SIZE;
	case PROTO_APP_ATTITUDE_ID:
		return PROTO_APP_ATTITUDE_SIZE;
	case PROTO_APP_STATS_ID:
		return PROTO_APP_STATS_SIZE;
	case PROTO_APP_CONFIG_SET_ID:
		return PROTO_APP_CONFIG_SET_SIZE;
	case PROTO_APP_CONFIG_ID:
		return PROTO_APP_CONFIG_SIZE;
	case PROTO_APP_TDOA_ID:
		return PROTO_APP_TDOA_SIZE;
	case PROTO_APP_ERROR_ID:
		return PROTO_APP_ERROR_SIZE;
	default:
		return UWBLOC_ERR_TYPE;
	}
}

/* The crc_extra byte of a app message type, or UWBLOC_ERR_TYPE. */
static inline int proto_app_crc_extra(uint8_t type)
{
	switch (type) {
	case PROTO_APP_POLL_ID:
		return PROTO_APP_POLL_CRC_EXTRA;
	case PROTO_APP_DISTANCES_ID:
		return PROTO_APP_DISTANCES_CRC_EXTRA;
	case PROTO_APP_ATTITUDE_ID:
		return PROTO_APP_ATTITUDE_CRC_EXTRA;
	case PROTO_APP_STATS_ID:
		return PROTO_APP_STATS_CRC_EXTRA;
	case PROTO_APP_CONFIG_SET_ID:
		return PROTO_APP_CONFIG_SET_CRC_EXTRA;
	case PROTO_APP_CONFIG_ID:
		return PROTO_APP_CONFIG_CRC_EXTRA;
	case PROTO_APP_TDOA_ID:
		return PROTO_APP_TDOA_CRC_EXTRA;
	case PROTO_APP_ERROR_ID:
		return PROTO_APP_ERROR_CRC_EXTRA;
	default:
		return UWBLOC_ERR_TYPE;
	}
}

#endif
