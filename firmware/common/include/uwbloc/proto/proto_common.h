/* Generated from protocol/uwbloc.yaml by protocol/generate.py — do not edit. */
/* uwbloc wire protocol version 6: constants, error codes, enums, flags,
 * little-endian helpers and the structs shared by messages. */
#ifndef UWBLOC_PROTO_COMMON_H
#define UWBLOC_PROTO_COMMON_H

#include "uwbloc/port.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define PROTO_VERSION 6
#define PROTO_SPEC_HASH 0x50305b7du /* layout hash of the whole spec */

/* A core written against another spec version must not build against these headers. */
#if defined(UWBLOC_CORE_EXPECTS_PROTO) && UWBLOC_CORE_EXPECTS_PROTO != PROTO_VERSION
#error "uwbloc/proto headers are protocol version 6 but UWBLOC_CORE_EXPECTS_PROTO differs: regenerate them (python protocol/generate.py) or update the core"
#endif

/* Constants */
#define PROTO_TICK_HZ 63897600000ULL /* DW1000 time base, 128 x 499.2 MHz (one tick = 15.650040 ps) */
#define PROTO_TIMESTAMP_BITS 40 /* DW1000 timestamps wrap every 2^40 ticks (17.2074 s) */
#define PROTO_SPEED_OF_LIGHT_MPS 299702547 /* radio propagation speed in air, Decawave's value */
#define PROTO_MAX_ANCHORS 16 /* anchors one tag ranges, or one calibration run handles (ids are 0-255, not indices) */
#define PROTO_DISTANCES_PER_PAGE 6 /* anchor entries in one app_distances reply */
#define PROTO_STATS_PER_PAGE 2 /* anchor entries in one app_stats reply */
#define PROTO_AGE_SATURATION_MS 255 /* distance_entry.age_ms saturates here (255 means this long or longer) */
#define PROTO_PAN_ID 0xDECA /* default 802.15.4 PAN id of an uwbloc network */
#define PROTO_ADDR_ANCHOR_BASE 0x100 /* anchor n (0-255, as the Crazyflie numbers them) is ADDR_ANCHOR_BASE + n */
#define PROTO_ADDR_TAG_BASE 0x200 /* tag n is ADDR_TAG_BASE + n, n = the last byte of its Crazyradio address (0-255) */
#define PROTO_ADDR_BASE_STATION 0x300 /* short address of the base station */
#define PROTO_ADDR_BROADCAST 0xFFFF /* 802.15.4 broadcast short address */
#define PROTO_FRAME_CONTROL_DATA 0x8841 /* 802.15.4 data frame, PAN id compression, 16-bit dst and src */
#define PROTO_TDOA_REMOTES 8 /* other anchors' latest packets one TDoA anchor packet reports */
#define PROTO_TDOA_PER_PAGE 4 /* TDoA pairs in one app_tdoa reply */
#define PROTO_TDOA_PAIRS 16 /* TDoA pairs the tag's table holds */
#define PROTO_MAX_SLOTS 16 /* time slots one TWR room can have (slot_count 0 = no slots: free ranging) */
#define PROTO_SLOT_AUTO 0xFF /* app_config_set.slot: the slot is the last byte of the Crazyradio address modulo slot_count */
#define PROTO_PHASE_UNKNOWN 0xFFFFFFFFu /* a phase_us of a node that holds no slot schedule */

/* Engine parameters: the one table of timeouts, gaps and tries that the firmware images,
 * the simulator and replay all use (not part of the spec hash: no byte on a link depends
 * on them). */
#define PROTO_PARAM_TAG_REPLY_TIMEOUT_US 2000u /* the tag waits this long for ANSWER, and again for REPORT (an anchor replies from its main loop) */
#define PROTO_PARAM_TAG_RANGING_GAP_US 500u /* idle time between two of the tag's rangings */
#define PROTO_PARAM_TAG_STALE_US 500000u /* a distance-table entry without a good ranging for this long is flagged STALE */
#define PROTO_PARAM_TAG_DEFAULT_ANCHORS 6u /* anchors 0 .. n-1 the deck ranges until the host configures it */
#define PROTO_PARAM_ANCHOR_FINAL_TIMEOUT_US 5000u /* an anchor waits this long for the FINAL after its ANSWER (a PING of any tag preempts the wait) */
#define PROTO_PARAM_LOCALIZE_REPLY_TIMEOUT_US 2000u /* self-localization: the initiating anchor waits this long for ANSWER and for REPORT */
#define PROTO_PARAM_LOCALIZE_RANGING_GAP_US 0u /* self-localization: idle time between two rangings (0: back to back) */
#define PROTO_PARAM_LOCALIZE_ACK_TIMEOUT_US 2000u /* wait for LOCALIZE_ACK before sending the token again */
#define PROTO_PARAM_LOCALIZE_TOKEN_TRIES 5u /* LOCALIZE transmissions before an anchor is skipped */
#define PROTO_PARAM_LOCALIZE_ATTEMPTS_PER_RANGING 3u /* a pair ends after rangings x this many attempts at most */
#define PROTO_PARAM_LOCALIZE_TX_TIMEOUT_US 5000u /* a transmission whose PACKET_SENT never comes is taken as sent after this long */
#define PROTO_PARAM_LOCALIZE_MCU_MARGIN_US 500u /* slack for the token sender's microcontroller between its ACK timeout and its next transmission */
#define PROTO_PARAM_BASE_SILENCE_MARGIN_US 500000u /* added to the longest healthy silence before the base station gives a session up */
#define PROTO_PARAM_RADIO_RETRY_US 1000u /* an engine whose radio refused to listen tries again after this long */
#define PROTO_PARAM_TDMA_SLOT_US 8600u /* length of one time slot: six DS-TWR exchanges (a round of six anchors) at 6.8 Mbps with a 128-symbol preamble */
#define PROTO_PARAM_TDMA_GUARD_US 300u /* a tag's first PING RMARKER comes no earlier than this after its slot starts (preamble, sync error) */
#define PROTO_PARAM_TDMA_EXCHANGE_US 1300u /* budget of one exchange from the PING's RMARKER to the end of the REPORT: none starts later in its slot */
#define PROTO_PARAM_TDMA_REPLY_TIMEOUT_US 600u /* in its slot the tag waits at most this long for ANSWER and for REPORT (a lost frame must not eat the slot) */
#define PROTO_PARAM_TDMA_FINAL_CUTOFF_US 700u /* a tag sends no FINAL later than this before its slot ends (it gives the exchange up) */
#define PROTO_PARAM_TDMA_TOLERANCE_US 150u /* an anchor accepts a PING this far outside its slot's window (the tags' sync error) */
#define PROTO_PARAM_TDMA_ANCHOR_GAIN_SHIFT 3u /* an anchor moves its schedule by 1/2^this of a tag's disagreement per accepted PING */
#define PROTO_PARAM_TDMA_ANCHOR_DISPUTES 3u /* an anchor takes the tags' word over its schedule after this many PINGs in a row it refused that their senders placed in their slots */
#define PROTO_PARAM_TDMA_ANCHOR_HOLD_US 1000000u /* an anchor forgets its schedule after this long without an accepted slotted PING */
#define PROTO_PARAM_TDMA_TAG_HOLD_US 500000u /* a tag whose last ANSWER is older than this listens for the schedule again */
#define PROTO_PARAM_TDMA_TAG_LOST_RANGINGS 12u /* a tag listens for the schedule again after this many slotted rangings in a row without an ANSWER */
#define PROTO_PARAM_TDMA_DEFAULT_SLOTS 0u /* slot count of the deck until the host sets one (0: none; the deck listens at power-on and joins a room that runs slots) */

/* Error codes: every function of the core returns 0 or one of these. */
enum uwbloc_error {
	UWBLOC_OK = 0, /* success */
	UWBLOC_ERR_SHORT = -1, /* input shorter than the message */
	UWBLOC_ERR_LONG = -2, /* input longer than the message */
	UWBLOC_ERR_TYPE = -3, /* type byte names another message */
	UWBLOC_ERR_RANGE = -4, /* a field value is out of its range, not an enum member, or not its constant */
	UWBLOC_ERR_NOSPACE = -5, /* output buffer too small */
	UWBLOC_ERR_CRC = -6, /* checksum mismatch */
	UWBLOC_ERR_FRAMING = -7, /* malformed COBS frame */
	UWBLOC_ERR_ARG = -8, /* invalid argument */
	UWBLOC_ERR_STATE = -9, /* operation not allowed in the current state */
	UWBLOC_ERR_RADIO = -10, /* the radio refused or failed an operation */
	UWBLOC_ERR_TIMEOUT = -11, /* no answer in time */
	UWBLOC_ERR_OVERFLOW = -12, /* an interval is too long for exact 64-bit TWR arithmetic */
	UWBLOC_ERR_HW = -13, /* hardware did not respond as expected (e.g. wrong device id) */
};

/* payload type of an UWB frame; a reply has type = request type + 1 (seed 2.1.1) */
enum proto_uwb_type {
	PROTO_UWB_TYPE_PING = 1,
	PROTO_UWB_TYPE_ANSWER = 2,
	PROTO_UWB_TYPE_FINAL = 3,
	PROTO_UWB_TYPE_REPORT = 4,
	PROTO_UWB_TYPE_LOCALIZE = 16,
	PROTO_UWB_TYPE_LOCALIZE_ACK = 17,
	PROTO_UWB_TYPE_ANCHOR_RANGE = 18,
	PROTO_UWB_TYPE_LOCALIZE_DONE = 19,
	PROTO_UWB_TYPE_TDOA = 32,
};
static inline int proto_uwb_type_is_valid(int64_t v)
{
	switch (v) {
	case 1:
	case 2:
	case 3:
	case 4:
	case 16:
	case 17:
	case 18:
	case 19:
	case 32:
		return 1;
	default:
		return 0;
	}
}

/* first byte of a Crazyradio app-channel packet */
enum proto_app_type {
	PROTO_APP_TYPE_POLL = 0x1,
	PROTO_APP_TYPE_CONFIG_SET = 0x2,
	PROTO_APP_TYPE_DISTANCES = 0x81,
	PROTO_APP_TYPE_ATTITUDE = 0x82,
	PROTO_APP_TYPE_STATS = 0x83,
	PROTO_APP_TYPE_CONFIG = 0x84,
	PROTO_APP_TYPE_TDOA = 0x85,
	PROTO_APP_TYPE_ERROR = 0xEE,
};
static inline int proto_app_type_is_valid(int64_t v)
{
	switch (v) {
	case 1:
	case 2:
	case 129:
	case 130:
	case 131:
	case 132:
	case 133:
	case 238:
		return 1;
	default:
		return 0;
	}
}

/* what a poll request asks for */
enum proto_poll_kind {
	PROTO_POLL_KIND_DISTANCES = 1,
	PROTO_POLL_KIND_ATTITUDE = 2,
	PROTO_POLL_KIND_STATS = 3,
	PROTO_POLL_KIND_CONFIG = 4,
	PROTO_POLL_KIND_TDOA = 5,
};
static inline int proto_poll_kind_is_valid(int64_t v)
{
	switch (v) {
	case 1:
	case 2:
	case 3:
	case 4:
	case 5:
		return 1;
	default:
		return 0;
	}
}

/* what the Crazyflie's radio does: two-way ranging with the anchors, or listening to TDoA anchors (docs/tdoa.md) */
enum proto_tag_mode {
	PROTO_TAG_MODE_TWR = 0,
	PROTO_TAG_MODE_TDOA = 1,
};
static inline int proto_tag_mode_is_valid(int64_t v)
{
	switch (v) {
	case 0:
	case 1:
		return 1;
	default:
		return 0;
	}
}

/* first byte of a base-station serial frame (inside COBS, before the CRC) */
enum proto_serial_type {
	PROTO_SERIAL_TYPE_START_LOCALIZE = 0x1,
	PROTO_SERIAL_TYPE_STATUS_REQUEST = 0x2,
	PROTO_SERIAL_TYPE_ANCHOR_RANGE = 0x81,
	PROTO_SERIAL_TYPE_LOCALIZE_DONE = 0x82,
	PROTO_SERIAL_TYPE_STATUS = 0x83,
	PROTO_SERIAL_TYPE_ERROR = 0xEE,
};
static inline int proto_serial_type_is_valid(int64_t v)
{
	switch (v) {
	case 1:
	case 2:
	case 129:
	case 130:
	case 131:
	case 238:
		return 1;
	default:
		return 0;
	}
}

/* state of the base station */
enum proto_base_state {
	PROTO_BASE_STATE_IDLE = 0,
	PROTO_BASE_STATE_LOCALIZING = 1,
	PROTO_BASE_STATE_FAULT = 2,
};
static inline int proto_base_state_is_valid(int64_t v)
{
	switch (v) {
	case 0:
	case 1:
	case 2:
		return 1;
	default:
		return 0;
	}
}

/* what a serial_localize_done reports */
enum proto_localize_end {
	PROTO_LOCALIZE_END_TURN = 0,
	PROTO_LOCALIZE_END_COMPLETE = 1,
	PROTO_LOCALIZE_END_GAVE_UP = 2,
};
static inline int proto_localize_end_is_valid(int64_t v)
{
	switch (v) {
	case 0:
	case 1:
	case 2:
		return 1;
	default:
		return 0;
	}
}

/* status of one anchor's entry in the onboard distance table */
#define PROTO_DIST_FLAG_VALID 0x01u /* the entry holds a distance (some ranging has succeeded) */
#define PROTO_DIST_FLAG_FRESH 0x02u /* a ranging succeeded that no reply the host acknowledged (app_poll.seen_seq) carried yet */
#define PROTO_DIST_FLAG_REPLACED 0x04u /* the latest ranging failed; the value is the last valid one (seed 5.3.2) */
#define PROTO_DIST_FLAG_CORRECTED 0x08u /* the latest value was limited by the eq. 5.2 threshold correction */
#define PROTO_DIST_FLAG_STALE 0x10u /* no successful ranging within the table's stale time */
#define PROTO_DIST_FLAG_ALL 0x1fu

/* state of a TDoA anchor, in each of its packets */
#define PROTO_TDOA_FLAG_TX_TIME 0x01u /* tx_time is this packet's transmit time (clear in an anchor's first packets) */
#define PROTO_TDOA_FLAG_SYNCED 0x02u /* the anchor took its slot from another anchor's packet in the last cycle */
#define PROTO_TDOA_FLAG_ALL 0x03u

/* Little-endian byte helpers: the wire format never depends on the host's endianness or
 * alignment, and floats go through memcpy (no pointer punning). */
static inline void proto_put_u8(uint8_t *p, uint8_t v) { p[0] = v; }
static inline void proto_put_u16(uint8_t *p, uint16_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
}
static inline void proto_put_u32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
	p[2] = (uint8_t)(v >> 16);
	p[3] = (uint8_t)(v >> 24);
}
static inline void proto_put_u64(uint8_t *p, uint64_t v)
{
	proto_put_u32(p, (uint32_t)v);
	proto_put_u32(p + 4, (uint32_t)(v >> 32));
}
static inline void proto_put_i8(uint8_t *p, int8_t v) { proto_put_u8(p, (uint8_t)v); }
static inline void proto_put_i16(uint8_t *p, int16_t v) { proto_put_u16(p, (uint16_t)v); }
static inline void proto_put_i32(uint8_t *p, int32_t v) { proto_put_u32(p, (uint32_t)v); }
static inline void proto_put_i64(uint8_t *p, int64_t v) { proto_put_u64(p, (uint64_t)v); }
static inline void proto_put_f32(uint8_t *p, float v)
{
	uint32_t u;
	memcpy(&u, &v, sizeof u);
	proto_put_u32(p, u);
}
static inline void proto_put_f64(uint8_t *p, double v)
{
	uint64_t u;
	memcpy(&u, &v, sizeof u);
	proto_put_u64(p, u);
}

static inline uint8_t proto_get_u8(const uint8_t *p) { return p[0]; }
static inline uint16_t proto_get_u16(const uint8_t *p)
{
	return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}
static inline uint32_t proto_get_u32(const uint8_t *p)
{
	return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline uint64_t proto_get_u64(const uint8_t *p)
{
	return (uint64_t)proto_get_u32(p) | ((uint64_t)proto_get_u32(p + 4) << 32);
}
/* Two's complement on every target uwbloc runs on (C23 requires it). */
static inline int8_t proto_get_i8(const uint8_t *p) { return (int8_t)proto_get_u8(p); }
static inline int16_t proto_get_i16(const uint8_t *p) { return (int16_t)proto_get_u16(p); }
static inline int32_t proto_get_i32(const uint8_t *p) { return (int32_t)proto_get_u32(p); }
static inline int64_t proto_get_i64(const uint8_t *p) { return (int64_t)proto_get_u64(p); }
static inline float proto_get_f32(const uint8_t *p)
{
	uint32_t u = proto_get_u32(p);
	float v;
	memcpy(&v, &u, sizeof v);
	return v;
}
static inline double proto_get_f64(const uint8_t *p)
{
	uint64_t u = proto_get_u64(p);
	double v;
	memcpy(&v, &u, sizeof v);
	return v;
}

/* struct mac_header (9 bytes): 802.15.4 MAC header with 16-bit addresses and PAN id compression
 *    0   2  frame_control: u16 = 0x8841
 *    2   1  seq: u8
 *    3   2  pan_id: u16
 *    5   2  dst: u16
 *    7   2  src: u16
 */
#define PROTO_MAC_HEADER_SIZE 9
struct proto_mac_header {
	uint8_t seq; /* ranging sequence number; replies echo it */
	uint16_t pan_id;
	uint16_t dst;
	uint16_t src;
};

/* 0, or UWBLOC_ERR_RANGE when a field is out of its range. */
static inline int proto_mac_header_check(const struct proto_mac_header *s)
{
	(void)s;
	return UWBLOC_OK;
}

/* Writes 9 bytes at p (constants included); check first, see proto_mac_header_check(). */
static inline void proto_mac_header_put(const struct proto_mac_header *s, uint8_t *p)
{
	proto_put_u16(p + 0, 0x8841); /* frame_control */
	proto_put_u8(p + 2, s->seq);
	proto_put_u16(p + 3, s->pan_id);
	proto_put_u16(p + 5, s->dst);
	proto_put_u16(p + 7, s->src);
}

/* Reads 9 bytes at p: 0, or UWBLOC_ERR_RANGE for a wrong constant or a value out of
 * range (*s is written only on success). */
static inline int proto_mac_header_get(struct proto_mac_header *s, const uint8_t *p)
{
	struct proto_mac_header t;
	if (proto_get_u16(p + 0) != 0x8841)
		return UWBLOC_ERR_RANGE;
	t.seq = proto_get_u8(p + 2);
	t.pan_id = proto_get_u16(p + 3);
	t.dst = proto_get_u16(p + 5);
	t.src = proto_get_u16(p + 7);
	*s = t;
	return UWBLOC_OK;
}

/* struct distance_entry (4 bytes)
 *    0   2  distance_mm: u16
 *    2   1  flags: u8 (flags dist_flag)
 *    3   1  age_ms: u8
 */
#define PROTO_DISTANCE_ENTRY_SIZE 4
struct proto_distance_entry {
	uint16_t distance_mm; /* 0 = no value yet; saturates at 65535 */
	uint8_t flags;
	uint8_t age_ms; /* time since this anchor's last successful ranging, saturating */
};

/* 0, or UWBLOC_ERR_RANGE when a field is out of its range. */
static inline int proto_distance_entry_check(const struct proto_distance_entry *s)
{
	if (((uint64_t)s->flags & ~(uint64_t)PROTO_DIST_FLAG_ALL) != 0u)
		return UWBLOC_ERR_RANGE;
	return UWBLOC_OK;
}

/* Writes 4 bytes at p (constants included); check first, see proto_distance_entry_check(). */
static inline void proto_distance_entry_put(const struct proto_distance_entry *s, uint8_t *p)
{
	proto_put_u16(p + 0, s->distance_mm);
	proto_put_u8(p + 2, s->flags);
	proto_put_u8(p + 3, s->age_ms);
}

/* Reads 4 bytes at p: 0, or UWBLOC_ERR_RANGE for a wrong constant or a value out of
 * range (*s is written only on success). */
static inline int proto_distance_entry_get(struct proto_distance_entry *s, const uint8_t *p)
{
	struct proto_distance_entry t;
	t.distance_mm = proto_get_u16(p + 0);
	t.flags = proto_get_u8(p + 2);
	t.age_ms = proto_get_u8(p + 3);
	if (proto_distance_entry_check(&t) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	*s = t;
	return UWBLOC_OK;
}

/* struct tdoa_remote (8 bytes): what a TDoA anchor heard of another anchor's latest packet
 *    0   1  anchor: u8
 *    1   1  seq: u8
 *    2   4  rx_time: u32
 *    6   2  distance_mm: u16
 */
#define PROTO_TDOA_REMOTE_SIZE 8
struct proto_tdoa_remote {
	uint8_t anchor; /* the other anchor's id */
	uint8_t seq; /* sequence number of its latest packet heard */
	uint32_t rx_time; /* receive time of that packet, low 32 bits of this anchor's clock */
	uint16_t distance_mm; /* this anchor's filtered distance to it (0 = not measured yet) */
};

/* 0, or UWBLOC_ERR_RANGE when a field is out of its range. */
static inline int proto_tdoa_remote_check(const struct proto_tdoa_remote *s)
{
	(void)s;
	return UWBLOC_OK;
}

/* Writes 8 bytes at p (constants included); check first, see proto_tdoa_remote_check(). */
static inline void proto_tdoa_remote_put(const struct proto_tdoa_remote *s, uint8_t *p)
{
	proto_put_u8(p + 0, s->anchor);
	proto_put_u8(p + 1, s->seq);
	proto_put_u32(p + 2, s->rx_time);
	proto_put_u16(p + 6, s->distance_mm);
}

/* Reads 8 bytes at p: 0, or UWBLOC_ERR_RANGE for a wrong constant or a value out of
 * range (*s is written only on success). */
static inline int proto_tdoa_remote_get(struct proto_tdoa_remote *s, const uint8_t *p)
{
	struct proto_tdoa_remote t;
	t.anchor = proto_get_u8(p + 0);
	t.seq = proto_get_u8(p + 1);
	t.rx_time = proto_get_u32(p + 2);
	t.distance_mm = proto_get_u16(p + 6);
	*s = t;
	return UWBLOC_OK;
}

/* struct tdoa_entry (6 bytes)
 *    0   1  anchor_a: u8
 *    1   1  anchor_b: u8
 *    2   2  tdoa_mm: i16
 *    4   1  count: u8
 *    5   1  age_ms: u8
 */
#define PROTO_TDOA_ENTRY_SIZE 6
struct proto_tdoa_entry {
	uint8_t anchor_a;
	uint8_t anchor_b;
	int16_t tdoa_mm; /* mean of distance to anchor_b minus distance to anchor_a, saturating */
	uint8_t count; /* TDoA measurements in the mean (new since the previous latch), saturating */
	uint8_t age_ms; /* age of the mean's measurement time when this page was sent, saturating */
};

/* 0, or UWBLOC_ERR_RANGE when a field is out of its range. */
static inline int proto_tdoa_entry_check(const struct proto_tdoa_entry *s)
{
	(void)s;
	return UWBLOC_OK;
}

/* Writes 6 bytes at p (constants included); check first, see proto_tdoa_entry_check(). */
static inline void proto_tdoa_entry_put(const struct proto_tdoa_entry *s, uint8_t *p)
{
	proto_put_u8(p + 0, s->anchor_a);
	proto_put_u8(p + 1, s->anchor_b);
	proto_put_i16(p + 2, s->tdoa_mm);
	proto_put_u8(p + 4, s->count);
	proto_put_u8(p + 5, s->age_ms);
}

/* Reads 6 bytes at p: 0, or UWBLOC_ERR_RANGE for a wrong constant or a value out of
 * range (*s is written only on success). */
static inline int proto_tdoa_entry_get(struct proto_tdoa_entry *s, const uint8_t *p)
{
	struct proto_tdoa_entry t;
	t.anchor_a = proto_get_u8(p + 0);
	t.anchor_b = proto_get_u8(p + 1);
	t.tdoa_mm = proto_get_i16(p + 2);
	t.count = proto_get_u8(p + 4);
	t.age_ms = proto_get_u8(p + 5);
	*s = t;
	return UWBLOC_OK;
}

/* struct stats_entry (13 bytes)
 *    0   1  anchor_id: u8
 *    1   4  rangings: u32
 *    5   4  failures: u32
 *    9   4  corrections: u32
 */
#define PROTO_STATS_ENTRY_SIZE 13
struct proto_stats_entry {
	uint8_t anchor_id; /* entries past anchor_total are unused (all zero) */
	uint32_t rangings; /* ranging attempts */
	uint32_t failures; /* failed rangings (bad readings, replaced by the last value) */
	uint32_t corrections; /* readings limited by the eq. 5.2 correction */
};

/* 0, or UWBLOC_ERR_RANGE when a field is out of its range. */
static inline int proto_stats_entry_check(const struct proto_stats_entry *s)
{
	(void)s;
	return UWBLOC_OK;
}

/* Writes 13 bytes at p (constants included); check first, see proto_stats_entry_check(). */
static inline void proto_stats_entry_put(const struct proto_stats_entry *s, uint8_t *p)
{
	proto_put_u8(p + 0, s->anchor_id);
	proto_put_u32(p + 1, s->rangings);
	proto_put_u32(p + 5, s->failures);
	proto_put_u32(p + 9, s->corrections);
}

/* Reads 13 bytes at p: 0, or UWBLOC_ERR_RANGE for a wrong constant or a value out of
 * range (*s is written only on success). */
static inline int proto_stats_entry_get(struct proto_stats_entry *s, const uint8_t *p)
{
	struct proto_stats_entry t;
	t.anchor_id = proto_get_u8(p + 0);
	t.rangings = proto_get_u32(p + 1);
	t.failures = proto_get_u32(p + 5);
	t.corrections = proto_get_u32(p + 9);
	*s = t;
	return UWBLOC_OK;
}

#endif
