/* Time slots for two-way ranging by several Crazyflies in one room (docs/multi-tag.md).
 *
 * A superframe is slot_count slots of PROTO_PARAM_TDMA_SLOT_US; a tag ranges only in its own
 * slot, and an anchor answers a PING only when the PING's RMARKER falls in the sender's slot.
 * There is no master and no extra frame on the air:
 *  - every anchor keeps the superframe on its own DW1000 clock (a `tdma_schedule`) and says in
 *    each ANSWER where the PING fell in it;
 *  - a tag (a `tdma_tag`) takes the superframe from every ANSWER and says in each PING where it
 *    believes the PING falls; an anchor moves its schedule by 1/2^TDMA_ANCHOR_GAIN_SHIFT of the
 *    disagreement, so the anchors' schedules stay one while their crystals drift apart;
 *  - an anchor without a schedule takes the first slotted PING's word for it, and one whose
 *    schedule the tags keep contradicting (TDMA_ANCHOR_DISPUTES PINGs in a row it refused,
 *    each placed in its sender's slot by its sender) takes theirs: two tags that found a
 *    schedule each on different anchors end on one; a tag without
 *    one listens (the radio's frame filter is off) for another tag's PING and its ANSWER, and
 *    only when two superframes and a random part pass in silence does it found the schedule
 *    with a PING of its own;
 *  - a tag the host has not given slots (`follow`) listens at power-on, and again after a run
 *    of unanswered PINGs, for a room that runs slots: it takes the room's slot count and the
 *    slot of its address, so a Crazyflie switched on in a busy room does not range over it.
 * Phases are microseconds within the superframe; time on the tag is the platform's `now`.
 */
#ifndef UWBLOC_TDMA_H
#define UWBLOC_TDMA_H

#include "uwbloc/radio.h"
#include "uwbloc/proto/proto_common.h"

/* Where a PING's RMARKER may fall in `slot`: [first_us, last_us] of the superframe. */
struct tdma_window {
	uint32_t first_us;
	uint32_t last_us;
};

struct tdma_window tdma_window_of(uint8_t slot);
/* Superframe length; 0 for slot_count 0 (no slots). */
uint32_t tdma_frame_us(uint8_t slot_count);

/* What a PING says about its slot (the uwb_ping fields). */
struct tdma_claim {
	uint8_t slot;
	uint8_t slot_count; /* 0: no slots */
	uint32_t phase_us;  /* PROTO_PHASE_UNKNOWN: the sender holds no schedule */
};

/* --- anchor side */

struct tdma_schedule {
	bool valid;
	uint8_t slot_count;
	uwb_ts origin;              /* radio time of a superframe start, under one superframe before the last PING judged */
	uint64_t frame_ticks;
	uwbloc_time_us accepted_us; /* the last accepted slotted PING */
	uint8_t disputes;           /* refused PINGs in a row whose senders placed them in their slots */
};

enum tdma_verdict {
	TDMA_VERDICT_FREE = 0, /* no slots on either side: answer as without slots */
	TDMA_VERDICT_ANSWER,   /* in the sender's slot: answer */
	TDMA_VERDICT_REFUSE,   /* out of slot, another slot count, or unslotted while slots run */
};

/* Judge a PING received at radio time rx_ts (platform time now). On ANSWER, *phase_us is where
 * its RMARKER fell in the schedule (what the ANSWER reports), else PROTO_PHASE_UNKNOWN. */
enum tdma_verdict tdma_schedule_judge(struct tdma_schedule *s, const struct tdma_claim *ping, uwb_ts rx_ts,
				      uwbloc_time_us now, uint32_t *phase_us);

/* --- tag side */

enum tdma_tag_state {
	TDMA_TAG_OFF = 0, /* no slots: range freely (after listening for a room's, with `follow`) */
	TDMA_TAG_LISTEN,  /* no schedule: listening for one (or founding it at listen_until_us) */
	TDMA_TAG_HEARD,   /* schedule overheard (coarse): the first PING aims at the middle of the slot */
	TDMA_TAG_SYNCED,  /* schedule from an ANSWER to our own PING */
};

struct tdma_tag {
	uint8_t slot;
	uint8_t slot_count;
	uint8_t address_slot;      /* the slot of our address is address_slot modulo the count */
	bool follow;               /* no slots from the host: take the room's */
	enum tdma_tag_state state;
	uwbloc_time_us sample_us;  /* a PING started at sample_us has its RMARKER ... */
	uint32_t sample_phase_us;  /* ... at this phase */
	uwbloc_time_us synced_us;  /* when the sample was taken */
	uint8_t misses;            /* slotted exchanges in a row without an ANSWER */
	uint32_t tx_lag_us;        /* our PINGs: from tx_start to PACKET_SENT (0 until one is sent) */
	uwbloc_time_us listen_until_us; /* LISTEN: found the schedule then if nothing is heard (0: not set) */
	bool heard_ping;           /* LISTEN: a slotted PING heard, waiting for its ANSWER */
	uint16_t heard_src;
	uint8_t heard_seq;
	uwbloc_time_us heard_us;
	uint32_t rng;
};

/* slot_count 0: no slots (follow: the room's, once heard). UWBLOC_ERR_RANGE for slot_count >
 * PROTO_MAX_SLOTS or slot >= slot_count. */
int tdma_tag_init(struct tdma_tag *t, uint8_t slot, uint8_t slot_count, bool follow, uint8_t address_slot,
		  uint32_t seed);
/* The receiver should be on for other nodes' frames (tdma_tag_overheard) at now. */
bool tdma_tag_listening(const struct tdma_tag *t, uwbloc_time_us now);
/* When the next exchange may start (now: start it), entering LISTEN when the schedule is lost. */
uwbloc_time_us tdma_tag_next_start(struct tdma_tag *t, uwbloc_time_us now);
/* What a PING started now says (phase unknown unless SYNCED). */
struct tdma_claim tdma_tag_claim(const struct tdma_tag *t, uwbloc_time_us now);
/* After this, an exchange started at started_us sends no FINAL (the rest would leave the slot). */
uwbloc_time_us tdma_tag_final_cutoff(const struct tdma_tag *t, uwbloc_time_us started_us);
/* Our PING left the antenna `lag_us` after tx_start. */
void tdma_tag_ping_sent(struct tdma_tag *t, uwbloc_time_us lag_us);
/* An exchange started at started_us ended; `answer` is its ANSWER's slot count and phase, or
 * NULL when none came. */
void tdma_tag_exchange_done(struct tdma_tag *t, const struct tdma_claim *answer, uwbloc_time_us started_us,
			    uwbloc_time_us now);
/* Listening: a frame of another node, received at now. */
void tdma_tag_overheard(struct tdma_tag *t, const uint8_t *frame, size_t len, uwbloc_time_us now);

#endif
