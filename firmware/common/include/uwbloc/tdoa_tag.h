/* The listening tag of TDoA (docs/tdoa.md): it never transmits. For every anchor it hears it
 * estimates the anchor's clock against its own from the anchor's successive packets; each
 * packet of anchor A then gives one time difference against the anchor B whose packet both
 * A and the tag heard most recently:
 *
 *   B sends at tB; A hears it (rxA(B), A's clock) and later sends at txA (A's clock), which
 *   A's packet reports together with rxA(B) and the distance A-B. The tag heard B at rxT(B)
 *   and A at rxT(A) (its clock). In the tag's clock, with k the A -> tag clock ratio:
 *     (dA - dB) / c = rxT(A) - rxT(B) - k (txA - rxA(B) + tof(A, B))
 *   No clock needs to be synchronized, no anchor is a master, and only A's clock ratio is
 *   needed, over an interval of about one slot.
 *
 * The results go into the tag's TDoA table (tdoa_table.h), which the host polls. */
#ifndef UWBLOC_TDOA_TAG_H
#define UWBLOC_TDOA_TAG_H

#include "uwbloc/radio.h"
#include "uwbloc/tdoa_clock.h"
#include "uwbloc/tdoa_table.h"
#include "uwbloc/proto/proto_uwb.h"

#define TDOA_TAG_MAX_ANCHORS 16
#define TDOA_TAG_DEFAULT_GATE_TICKS 128u  /* 2 ns: gross clock outliers (corrupt stamps, clock jumps); NLOS is the host's */
#define TDOA_TAG_DEFAULT_EXCESS_MM 300u   /* |dA - dB| may exceed the A-B distance by this (noise) */

struct tdoa_tag_config {
	uint16_t pan_id;
	uint32_t clock_gate_ticks;  /* 0: default */
	uint32_t max_excess_mm;     /* 0: default */
};

struct tdoa_tag_anchor {
	bool used;
	bool tx_valid;
	uint8_t id, seq;
	uwb_ts rx_ts;               /* its latest packet, tag clock */
	uwb_ts tx_ts;               /* the same packet's transmit time, its clock */
	uwbloc_time_us heard_us;
	struct tdoa_clock clock;
	uint8_t dist_count;         /* its reported distances to others (symmetric fallback) */
	uint8_t dist_id[PROTO_TDOA_REMOTES];
	uint16_t dist_mm[PROTO_TDOA_REMOTES];
	uint32_t packets;
	uint32_t tdoas;             /* as the newer anchor of a pair */
};

struct tdoa_tag_counters {
	uint32_t frames;
	uint32_t ignored;        /* not a TDoA packet of this network */
	uint32_t tdoas;
	uint32_t clock_outliers; /* packets whose timing disagreed with their anchor's clock */
	uint32_t restarts;       /* an anchor's clock estimate started over (reboot, long silence) */
	uint32_t reordered;      /* packets older than, or the same as, the anchor's latest */
	uint32_t no_reference;   /* no other anchor's packet heard by both */
	uint32_t implausible;    /* |TDoA| beyond the anchors' distance */
	uint32_t radio_errors;   /* a radio op failed (receiver restarted after RADIO_RETRY_US) */
};

struct tdoa_tag {
	struct tdoa_tag_config cfg;
	struct radio radio;
	struct tdoa_tag_anchor anchor[TDOA_TAG_MAX_ANCHORS];
	struct tdoa_table table;
	struct tdoa_tag_counters count;
};

int tdoa_tag_init(struct tdoa_tag *t, const struct tdoa_tag_config *cfg, struct radio radio);
/* Listens; every good TDoA packet goes through tdoa_tag_on_packet(). Never has a deadline. */
uwbloc_time_us tdoa_tag_on_event(struct tdoa_tag *t, enum radio_event ev, uwbloc_time_us now);
/* One anchor packet received at rx_ts (tag clock) at platform time `now`. Returns 1 when it
 * gave a TDoA, 0 when not, or a negative error. */
int tdoa_tag_on_packet(struct tdoa_tag *t, const struct proto_uwb_tdoa *pkt, uwb_ts rx_ts, uwbloc_time_us now);

#endif
