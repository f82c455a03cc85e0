/* Anchor self-localization, the token holder's side (seed 4.3.2). The base station hands a
 * LOCALIZE token to the first anchor; the holder acknowledges it, ranges every other anchor of
 * the token's list `rangings` times as a tag would (twr_initiator), reports each good ranging to
 * the base station (ANCHOR_RANGE), announces the end of its turn (LOCALIZE_DONE) and passes the
 * token to the next anchor of the list, which must acknowledge it. An anchor that does not take
 * the token after `token_tries` transmissions is skipped (the token's skipped_mask); when no
 * anchor is left the token returns to the base station, which ends the sequence. The base
 * station runs this same engine without ranging: it starts the sequence with
 * localize_engine_begin() and completes it when the token comes back.
 *
 * Anchors are named by their ids (0-255) in the token's ascending list; every mask has bit i for
 * the list's entry i.
 *
 * An event handler like the other engines: never blocks, returns its next deadline. The engine
 * does not own the receiver outside its own exchanges: its container (anchor_engine, base_bridge)
 * reads each frame and hands the LOCALIZE / LOCALIZE_ACK ones to localize_engine_on_frame(),
 * except while localize_engine_owns_rx() (a DS-TWR exchange is under way), when every radio
 * event goes to localize_engine_on_event(). */
#ifndef UWBLOC_LOCALIZE_ENGINE_H
#define UWBLOC_LOCALIZE_ENGINE_H

#include "uwbloc/proto/proto_uwb.h"
#include "uwbloc/twr_initiator.h"

/* Index into a token's anchor list that names no anchor. */
#define LOCALIZE_NONE 0xFFu

enum localize_state {
	LOCALIZE_IDLE = 0,
	LOCALIZE_ACK_SENDING,    /* LOCALIZE_ACK to the sender in flight */
	LOCALIZE_SETTLE,         /* listening for a repeated token before the turn starts */
	LOCALIZE_RANGING,        /* a DS-TWR exchange with `peer` is under way */
	LOCALIZE_GAP,            /* between two rangings */
	LOCALIZE_REPORT_SENDING, /* ANCHOR_RANGE to the base station in flight */
	LOCALIZE_DONE_SENDING,   /* LOCALIZE_DONE to the base station in flight */
	LOCALIZE_TOKEN_SENDING,  /* LOCALIZE to `next` in flight */
	LOCALIZE_WAIT_ACK,       /* waiting for `next` to acknowledge */
};

/* How the latest token handling ended (valid while IDLE). */
enum localize_outcome {
	LOCALIZE_OUTCOME_NONE = 0,
	LOCALIZE_OUTCOME_PASSED,   /* the next holder acknowledged the token */
	LOCALIZE_OUTCOME_COMPLETE, /* the token came back to the base station: every anchor had its turn */
	LOCALIZE_OUTCOME_LOST,     /* the base station did not take the returned token */
};

/* The engine's own settings (the exchange's live in its initiator, twr.cfg). */
struct localize_timing {
	uint32_t ranging_gap_us;      /* idle time between two rangings (0: back to back) */
	uint32_t ack_timeout_us;      /* wait for LOCALIZE_ACK before sending the token again, > 0 */
	uint8_t token_tries;          /* LOCALIZE transmissions before an anchor is skipped, > 0 */
	uint8_t attempts_per_ranging; /* a pair ends after rangings * this attempts at most, > 0 */
};

struct localize_config {
	struct twr_initiator_config twr; /* own pan_id and address, reply timeout, antenna delay */
	struct localize_timing timing;
};

struct localize_counters {
	uint32_t rangings;     /* exchanges started */
	uint32_t failures;     /* exchanges without a distance */
	uint32_t reports;      /* ANCHOR_RANGE frames sent */
	uint32_t tokens_taken; /* turns started */
	uint32_t tokens_sent;  /* LOCALIZE transmissions, retries included */
	uint32_t duplicates;   /* repeated tokens, re-acknowledged */
	uint32_t ignored;      /* frames that were not for the engine now */
	uint32_t radio_errors; /* receiver starts the radio refused (the state's deadline recovers) */
};

struct localize_engine {
	struct localize_timing cfg;
	struct radio radio;
	struct twr_initiator twr;        /* twr.cfg: our pan id and address */
	enum localize_state state;
	enum localize_outcome outcome;
	struct proto_uwb_localize token; /* held or being passed; done/skipped masks kept current */
	uint16_t sender;                 /* who passed the token to us (0: we began the sequence) */
	uint8_t seq;                     /* MAC sequence number of our own frames */
	bool have_session;               /* last_session is valid */
	bool ack_only;                   /* the ACK in flight answers a repeat: back to the state before */
	enum localize_state resume;      /* state to return to after a repeat's ACK */
	uwbloc_time_us ack_started;      /* our latest ACK went to the radio then */
	uint32_t ack_air_us;             /* ... and took this long to send (a token takes at most twice) */
	uint8_t last_session;            /* the session whose token was taken last */
	bool completed;                  /* our handling of last_session is over */
	/* the turn; masks and indices refer to the token's anchor list */
	uint8_t self;         /* our index in the list, LOCALIZE_NONE if we are not in it */
	uint8_t peer;         /* index of the anchor being ranged */
	uint8_t good;         /* good rangings with peer */
	uint16_t attempts;    /* exchanges with peer */
	uwbloc_time_us pair_since; /* start of the pair or its latest good ranging */
	uint16_t answered_mask;
	uint16_t missing_mask;
	/* passing the token */
	uint16_t next;        /* address */
	uint8_t next_index;   /* its index, LOCALIZE_NONE for the base station */
	uint8_t tries;
	uwbloc_time_us deadline;
	struct localize_counters count;
};

/* An anchor's (or the base station's) configuration from the engine-parameter table
 * (PROTO_PARAM_LOCALIZE_*), at `address` on the network's PAN. */
void localize_config_default(struct localize_config *cfg, uint16_t address);

/* The bit of list index `index` in the token's masks; 0 for LOCALIZE_NONE. */
static inline uint16_t localize_bit(uint8_t index)
{
	return index < PROTO_MAX_ANCHORS ? (uint16_t)(1u << index) : 0u;
}

/* A token that can run: its fields in range, 1..PROTO_MAX_ANCHORS anchors, strictly ascending
 * ids (the order of the turns, no repeats). */
bool localize_token_valid(const struct proto_uwb_localize *token);

int localize_engine_init(struct localize_engine *le, const struct localize_config *cfg, struct radio radio);

/* Begin a sequence holding `token` without having been passed it (the base station, on the
 * host's request). Returns UWBLOC_ERR_STATE while busy, UWBLOC_ERR_RANGE for a token that cannot
 * run (see localize_token_valid), else UWBLOC_OK; the next deadline is then in le->deadline. */
int localize_engine_begin(struct localize_engine *le, const struct proto_uwb_localize *token, uwbloc_time_us now);

/* A frame the container has read (outside localize_engine_owns_rx()): a LOCALIZE for us starts a
 * turn or is re-acknowledged; LOCALIZE_ACK, or any frame of the session from the anchor the
 * token was passed to (its PINGs, reports), completes a pass. Returns the next deadline. */
uwbloc_time_us localize_engine_on_frame(struct localize_engine *le, const uint8_t *frame, size_t len,
					uwbloc_time_us now);

/* Radio events and timeouts while active. PACKET_RECEIVED outside an exchange reads the frame
 * and goes to localize_engine_on_frame(). Returns the next deadline, UWBLOC_NEVER once IDLE. */
uwbloc_time_us localize_engine_on_event(struct localize_engine *le, enum radio_event ev, uwbloc_time_us now);

bool localize_engine_active(const struct localize_engine *le);
/* A DS-TWR exchange is under way: every radio event, received frames included, is the engine's. */
bool localize_engine_owns_rx(const struct localize_engine *le);

#endif
