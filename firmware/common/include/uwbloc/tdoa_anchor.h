/* A TDoA anchor (docs/tdoa.md): broadcasts one packet per cycle in its own slot, with its
 * transmit time, what it heard of the other anchors' latest packets and its distances to them.
 * No master and no token: each anchor takes its slot from the latest packet it heard (the
 * slot of anchor j is known from j's packet, so anchor i transmits (slot_i - slot_j) slots
 * later), so a dead anchor leaves an empty slot and nothing else. Alone, an anchor runs on its
 * own cycle, shifted by a random number of slots each time so that two anchors whose packets
 * collide drift apart until they hear each other.
 *
 * The transmission is loaded as soon as the predecessor's packet has been heard (or its slot
 * has passed), and goes out at a radio time chosen on the radio's delayed-TX grid, so the
 * packet can carry its own transmit time. Anchor-to-anchor distances are measured from the
 * same packets by double-sided TWR (three packets: theirs, ours, theirs) and filtered. */
#ifndef UWBLOC_TDOA_ANCHOR_H
#define UWBLOC_TDOA_ANCHOR_H

#include "uwbloc/radio.h"
#include "uwbloc/proto/proto_uwb.h"

#define TDOA_ANCHOR_MAX_REMOTES 16
#define TDOA_MAX_SLOTS 32
/* The cycle stays below 2^30 ticks (16.8 ms) so the DS-TWR intervals between anchors are
 * exact in 64 bits (twr.h). */
#define TDOA_MAX_CYCLE_US 15000u
#define TDOA_ANCHOR_DEFAULT_GATE_MM 300u
#define TDOA_ANCHOR_DEFAULT_MARGIN_US 50u
/* Running mean of the first distances, then an exponential mean over this many. */
#define TDOA_ANCHOR_DISTANCE_AVERAGE 128u

struct tdoa_anchor_config {
	uint16_t pan_id;
	uint16_t address;       /* 802.15.4 source address */
	uint8_t anchor_id;      /* carried in every packet; 0-255 */
	uint8_t slot;           /* < slot_count, unique in the room */
	uint8_t slot_count;     /* the same for every anchor of the room */
	uint16_t slot_us;       /* the same for every anchor; longer than one packet */
	uint16_t distance_gate_mm; /* distance samples further than this from the mean are outliers; 0: default */
	uint16_t margin_us;     /* wait past the predecessor's expected packet before sending anyway; 0: default */
};

struct tdoa_anchor_remote {
	bool used;
	bool tx_valid;
	uint8_t id, seq, slot;
	uwb_ts rx_ts;           /* its latest packet, on this anchor's clock */
	uwb_ts tx_ts;           /* the same packet's transmit time, on its clock */
	uwbloc_time_us heard_us;
	int32_t dist_q8;        /* filtered distance, 1/256 mm */
	uint16_t dist_samples;
	uint8_t dist_bucket;
};

enum tdoa_anchor_state {
	TDOA_ANCHOR_STARTING = 0, /* listening before the first packet */
	TDOA_ANCHOR_LISTENING,
	TDOA_ANCHOR_SENDING,      /* a packet is loaded: the receiver is off until it has left */
};

struct tdoa_anchor_counters {
	uint32_t sent;
	uint32_t late;            /* the slot had passed when the packet was loaded: skipped */
	uint32_t tx_errors;
	uint32_t heard;
	uint32_t distance_samples;
	uint32_t distance_outliers;
	uint32_t slot_conflicts;  /* packets in this anchor's own slot, or of another cycle */
	uint32_t id_conflicts;    /* packets with this anchor's id */
	uint32_t stamp_changes;   /* the radio's TX delay changed: one packet carried a wrong time */
	uint32_t ignored;
	uint32_t radio_errors;    /* a receive start or timestamp read failed */
};

struct tdoa_anchor {
	struct tdoa_anchor_config cfg;
	struct radio radio;
	enum tdoa_anchor_state state;
	uint64_t slot_ticks;
	uint32_t cycle_us;
	uint8_t seq;              /* number of the latest packet sent */
	bool sent_any;
	uwb_ts last_tx;           /* transmit time of packet `seq` */
	bool tx_delay_known;
	uwb_ts tx_delay;          /* reported TX stamp minus the requested time */
	bool sending_delayed;
	uwb_ts sending_at;
	bool plan_valid;
	uwb_ts plan_at;           /* next transmission, radio time */
	uwbloc_time_us deadline;
	uwbloc_time_us heard_us;  /* latest packet of another anchor of this cycle */
	uint32_t rng;
	struct tdoa_anchor_remote remote[TDOA_ANCHOR_MAX_REMOTES];
	struct tdoa_anchor_counters count;
};

/* UWBLOC_ERR_ARG without a radio able to transmit at a given time (tx_start_at). */
int tdoa_anchor_init(struct tdoa_anchor *a, const struct tdoa_anchor_config *cfg, struct radio radio);
uwbloc_time_us tdoa_anchor_on_event(struct tdoa_anchor *a, enum radio_event ev, uwbloc_time_us now);
/* Filtered distance to anchor `id` in millimetres; 0 when not measured. */
uint16_t tdoa_anchor_distance_mm(const struct tdoa_anchor *a, uint8_t id);

#endif
