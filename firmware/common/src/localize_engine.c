/* The self-localization token (seed 4.3.2): take it, range every other anchor, report, pass it
 * on. Every transmission that needs an answer has a deadline and a retry, so an absent anchor
 * costs a bounded time and is named in the reports instead of stalling the sequence. */
#include "uwbloc/localize_engine.h"

#include "uwbloc/address.h"

void localize_config_default(struct localize_config *cfg, uint16_t address)
{
	if (cfg == NULL)
		return;
	*cfg = (struct localize_config){
		.twr = {
			.pan_id = PROTO_PAN_ID,
			.address = address,
			.reply_timeout_us = PROTO_PARAM_LOCALIZE_REPLY_TIMEOUT_US,
			.antenna_delay_ticks = 0,
		},
		.timing = {
			.ranging_gap_us = PROTO_PARAM_LOCALIZE_RANGING_GAP_US,
			.ack_timeout_us = PROTO_PARAM_LOCALIZE_ACK_TIMEOUT_US,
			.token_tries = PROTO_PARAM_LOCALIZE_TOKEN_TRIES,
			.attempts_per_ranging = PROTO_PARAM_LOCALIZE_ATTEMPTS_PER_RANGING,
		},
	};
}

bool localize_token_valid(const struct proto_uwb_localize *t)
{
	if (t == NULL || proto_uwb_localize_check(t) != UWBLOC_OK)
		return false;
	for (uint8_t i = 1u; i < t->anchor_count; i++)
		if (t->anchor_ids[i] <= t->anchor_ids[i - 1u])
			return false;
	return true;
}

/* Every index of the token's list. */
static uint16_t localize_all(const struct proto_uwb_localize *t)
{
	return (uint16_t)((1u << t->anchor_count) - 1u);
}

/* Lowest index in mask above `after` (LOCALIZE_NONE: from the start), LOCALIZE_NONE if none. */
static uint8_t localize_first(uint16_t mask, uint8_t after)
{
	for (uint8_t i = after == LOCALIZE_NONE ? 0u : (uint8_t)(after + 1u); i < PROTO_MAX_ANCHORS; i++)
		if ((mask & localize_bit(i)) != 0u)
			return i;
	return LOCALIZE_NONE;
}

/* Our index in the token's list, LOCALIZE_NONE if we are not an anchor of it. */
static uint8_t localize_self(const struct localize_engine *le)
{
	uint8_t id;
	if (!address_anchor_id(le->twr.cfg.address, &id))
		return LOCALIZE_NONE;
	for (uint8_t i = 0; i < le->token.anchor_count; i++)
		if (le->token.anchor_ids[i] == id)
			return i;
	return LOCALIZE_NONE;
}

int localize_engine_init(struct localize_engine *le, const struct localize_config *cfg, struct radio radio)
{
	if (le == NULL || cfg == NULL || radio.ops == NULL)
		return UWBLOC_ERR_ARG;
	const struct localize_timing *t = &cfg->timing;
	if (t->ack_timeout_us == 0u || t->token_tries == 0u || t->attempts_per_ranging == 0u)
		return UWBLOC_ERR_RANGE;
	*le = (struct localize_engine){0};
	le->cfg = *t;
	le->radio = radio;
	le->state = LOCALIZE_IDLE;
	le->deadline = UWBLOC_NEVER;
	le->self = LOCALIZE_NONE;
	return twr_initiator_init(&le->twr, &cfg->twr, radio);
}

bool localize_engine_active(const struct localize_engine *le)
{
	return le != NULL && le->state != LOCALIZE_IDLE;
}

bool localize_engine_owns_rx(const struct localize_engine *le)
{
	return le != NULL && le->state == LOCALIZE_RANGING;
}

static uwbloc_time_us localize_wait(struct localize_engine *le, enum localize_state state, uwbloc_time_us deadline)
{
	le->state = state;
	le->deadline = deadline;
	return deadline;
}

static uwbloc_time_us localize_idle(struct localize_engine *le, enum localize_outcome outcome)
{
	le->state = LOCALIZE_IDLE;
	le->outcome = outcome;
	le->deadline = UWBLOC_NEVER;
	return UWBLOC_NEVER;
}

static struct proto_mac_header localize_header(struct localize_engine *le, uint16_t dst)
{
	le->seq++;
	return (struct proto_mac_header){
		.seq = le->seq, .pan_id = le->twr.cfg.pan_id, .dst = dst, .src = le->twr.cfg.address,
	};
}

static bool localize_send(struct localize_engine *le, const uint8_t *frame, int len, unsigned flags)
{
	return len > 0 && le->radio.ops->tx_start(le->radio.user, frame, (size_t)len, flags) == 0;
}

/* In the states that wait for a frame, a frame that was not the one keeps the receiver on. */
static uwbloc_time_us localize_keep_listening(struct localize_engine *le)
{
	if ((le->state == LOCALIZE_SETTLE || le->state == LOCALIZE_WAIT_ACK) &&
	    le->radio.ops->rx_start(le->radio.user) < 0)
		le->count.radio_errors++; /* deaf until the state's deadline, which every wait has */
	return le->deadline;
}

/* The previous holder repeats the token until it hears our ACK, token_tries times at most, one
 * repeat per interval of its ACK timeout, the token's air time (at most twice our ACK's) and its
 * MCU's latency. The turn starts once every repeat it can still send would have been heard, so a
 * lost ACK cannot leave two holders on the air: with a shorter wait (two ACK timeouts), a lost ACK
 * and a lost first repeat let the turn start while the sender still repeats; its repeats and our
 * PINGs then come at nearly the same period, collide until it skips us, and the sequence ends with
 * nobody answering. Every repeat heard is acknowledged and starts the wait again. */
static uwbloc_time_us localize_settle(struct localize_engine *le, uwbloc_time_us now)
{
	uwbloc_time_us interval = (uwbloc_time_us)le->cfg.ack_timeout_us + 2u * (uwbloc_time_us)le->ack_air_us +
				  PROTO_PARAM_LOCALIZE_MCU_MARGIN_US;
	uwbloc_time_us repeats = le->cfg.token_tries > 1u ? (uwbloc_time_us)(le->cfg.token_tries - 1u) : 1u;
	return localize_wait(le, LOCALIZE_SETTLE, now + repeats * interval + le->cfg.ack_timeout_us);
}

static uwbloc_time_us localize_after_ack(struct localize_engine *le, uwbloc_time_us now)
{
	if (le->ack_only) {
		le->ack_only = false;
		if (le->resume == LOCALIZE_IDLE)
			return localize_idle(le, le->outcome);
	}
	return localize_settle(le, now);
}

static uwbloc_time_us localize_send_ack(struct localize_engine *le, uint16_t to, uint8_t session, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_LOCALIZE_ACK_SIZE];
	struct proto_uwb_localize_ack ack = {.hdr = localize_header(le, to), .session = session};
	int len = proto_uwb_localize_ack_encode(&ack, frame, sizeof frame);
	le->ack_started = now;
	le->ack_air_us = PROTO_PARAM_LOCALIZE_TX_TIMEOUT_US; /* until PACKET_SENT tells */
	if (!localize_send(le, frame, len, RADIO_TX_RX_AFTER))
		return localize_after_ack(le, now); /* unacknowledged: the sender will repeat */
	return localize_wait(le, LOCALIZE_ACK_SENDING, now + PROTO_PARAM_LOCALIZE_TX_TIMEOUT_US);
}

/* --- passing the token */

static uwbloc_time_us localize_send_token(struct localize_engine *le, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_LOCALIZE_SIZE];
	struct proto_uwb_localize token = le->token;
	token.hdr = localize_header(le, le->next);
	le->tries++;
	le->count.tokens_sent++;
	int len = proto_uwb_localize_encode(&token, frame, sizeof frame);
	if (!localize_send(le, frame, len, RADIO_TX_RX_AFTER)) /* a try that got no answer */
		return localize_wait(le, LOCALIZE_WAIT_ACK, now + le->cfg.ack_timeout_us);
	return localize_wait(le, LOCALIZE_TOKEN_SENDING, now + PROTO_PARAM_LOCALIZE_TX_TIMEOUT_US);
}

/* The next holder: the lowest anchor that neither had its turn nor was skipped, else the base
 * station. False at the base station when none is left: the sequence is complete. */
static bool localize_choose_next(struct localize_engine *le)
{
	const struct proto_uwb_localize *t = &le->token;
	uint16_t todo = (uint16_t)(localize_all(t) & ~t->done_mask & ~t->skipped_mask & ~localize_bit(le->self));
	uint8_t next = localize_first(todo, LOCALIZE_NONE);
	le->next_index = next;
	if (next == LOCALIZE_NONE) {
		if (le->twr.cfg.address == t->base_addr)
			return false;
		le->next = t->base_addr;
		return true;
	}
	le->next = address_anchor_of(t->anchor_ids[next]);
	return true;
}

static uwbloc_time_us localize_pass_start(struct localize_engine *le, uwbloc_time_us now)
{
	if (!localize_choose_next(le)) {
		le->completed = true;
		return localize_idle(le, LOCALIZE_OUTCOME_COMPLETE);
	}
	le->tries = 0u;
	return localize_send_token(le, now);
}

static uwbloc_time_us localize_ack_missing(struct localize_engine *le, uwbloc_time_us now)
{
	if (le->tries < le->cfg.token_tries)
		return localize_send_token(le, now);
	if (le->next_index == LOCALIZE_NONE) { /* the base station did not take it back */
		le->completed = true;
		return localize_idle(le, LOCALIZE_OUTCOME_LOST);
	}
	le->token.skipped_mask |= localize_bit(le->next_index);
	return localize_pass_start(le, now);
}

/* --- the turn: range every other anchor of the mask */

static uwbloc_time_us localize_turn_end(struct localize_engine *le, uwbloc_time_us now)
{
	le->token.done_mask |= localize_bit(le->self);
	if (le->self != LOCALIZE_NONE) {
		uint8_t frame[PROTO_UWB_LOCALIZE_DONE_SIZE];
		struct proto_uwb_localize_done done = {
			.hdr = localize_header(le, le->token.base_addr), .session = le->token.session,
			.anchor = le->token.anchor_ids[le->self], .answered_mask = le->answered_mask,
			.missing_mask = le->missing_mask,
		};
		int len = proto_uwb_localize_done_encode(&done, frame, sizeof frame);
		if (localize_send(le, frame, len, 0u))
			return localize_wait(le, LOCALIZE_DONE_SENDING, now + PROTO_PARAM_LOCALIZE_TX_TIMEOUT_US);
	}
	return localize_pass_start(le, now);
}

static uwbloc_time_us localize_range(struct localize_engine *le, uwbloc_time_us now);

static uwbloc_time_us localize_next_pair(struct localize_engine *le, uwbloc_time_us now)
{
	const struct proto_uwb_localize *t = &le->token;
	/* Only an anchor of the list ranges: the base station holds the token to pass it. */
	uint16_t todo = le->self != LOCALIZE_NONE
				? (uint16_t)(localize_all(t) & ~t->skipped_mask & ~localize_bit(le->self))
				: 0u;
	uint8_t peer = localize_first(todo, le->peer);
	if (peer == LOCALIZE_NONE)
		return localize_turn_end(le, now);
	le->peer = peer;
	le->good = 0u;
	le->attempts = 0u;
	le->pair_since = now;
	return localize_range(le, now);
}

static uwbloc_time_us localize_pair_continue(struct localize_engine *le, uwbloc_time_us now)
{
	const struct proto_uwb_localize *t = &le->token;
	bool enough = le->good >= t->rangings;
	bool tired = (uint32_t)le->attempts >= (uint32_t)t->rangings * le->cfg.attempts_per_ranging;
	bool silent = now - le->pair_since >= (uwbloc_time_us)t->pair_timeout_ms * 1000u;
	if (enough || tired || silent) {
		if (le->good == 0u)
			le->missing_mask |= localize_bit(le->peer);
		return localize_next_pair(le, now);
	}
	if (le->cfg.ranging_gap_us == 0u)
		return localize_range(le, now);
	return localize_wait(le, LOCALIZE_GAP, now + le->cfg.ranging_gap_us);
}

static uwbloc_time_us localize_ranged(struct localize_engine *le, uwbloc_time_us now)
{
	if (le->twr.result != UWBLOC_OK || le->twr.distance_mm <= 0) {
		le->count.failures++;
		return localize_pair_continue(le, now);
	}
	le->good++;
	le->pair_since = now;
	le->answered_mask |= localize_bit(le->peer);
	uint8_t frame[PROTO_UWB_ANCHOR_RANGE_SIZE];
	struct proto_uwb_anchor_range r = {
		.hdr = localize_header(le, le->token.base_addr), .session = le->token.session,
		.initiator = le->token.anchor_ids[le->self], .responder = le->token.anchor_ids[le->peer],
		.index = (uint8_t)(le->good - 1u), .distance_mm = le->twr.distance_mm,
	};
	int len = proto_uwb_anchor_range_encode(&r, frame, sizeof frame);
	if (localize_send(le, frame, len, 0u))
		return localize_wait(le, LOCALIZE_REPORT_SENDING, now + PROTO_PARAM_LOCALIZE_TX_TIMEOUT_US);
	return localize_pair_continue(le, now); /* the reading is lost; the pair goes on */
}

static uwbloc_time_us localize_range(struct localize_engine *le, uwbloc_time_us now)
{
	le->attempts++;
	le->count.rangings++;
	le->state = LOCALIZE_RANGING;
	uwbloc_time_us deadline = twr_initiator_start(&le->twr, address_anchor_of(le->token.anchor_ids[le->peer]), now);
	if (le->twr.state == TWR_INIT_DONE) /* the radio refused the PING */
		return localize_ranged(le, now);
	le->deadline = deadline;
	return deadline;
}

static uwbloc_time_us localize_turn_start(struct localize_engine *le, uwbloc_time_us now)
{
	le->count.tokens_taken++;
	le->answered_mask = 0u;
	le->missing_mask = 0u;
	le->peer = LOCALIZE_NONE;
	return localize_next_pair(le, now);
}

static void localize_hold(struct localize_engine *le, const struct proto_uwb_localize *token, uint16_t sender)
{
	le->token = *token;
	le->self = localize_self(le);
	le->sender = sender;
	le->last_session = token->session;
	le->have_session = true;
	le->completed = false;
	le->outcome = LOCALIZE_OUTCOME_NONE;
}

int localize_engine_begin(struct localize_engine *le, const struct proto_uwb_localize *token, uwbloc_time_us now)
{
	if (le == NULL || token == NULL)
		return UWBLOC_ERR_ARG;
	if (le->state != LOCALIZE_IDLE)
		return UWBLOC_ERR_STATE;
	if (!localize_token_valid(token))
		return UWBLOC_ERR_RANGE;
	localize_hold(le, token, 0u);
	(void)localize_turn_start(le, now);
	return UWBLOC_OK;
}

/* --- frames */

static uwbloc_time_us localize_on_token(struct localize_engine *le, const struct proto_uwb_localize *token,
					uint16_t sender, uwbloc_time_us now)
{
	if (le->state == LOCALIZE_SETTLE && token->session == le->token.session && sender == le->sender) {
		le->count.duplicates++;
		le->ack_only = true;
		le->resume = LOCALIZE_SETTLE;
		return localize_send_ack(le, sender, token->session, now);
	}
	if (le->state != LOCALIZE_IDLE) {
		le->count.ignored++;
		return localize_keep_listening(le);
	}
	if (le->have_session && le->completed && token->session == le->last_session) {
		le->count.duplicates++; /* our turn of this session is over: only say so */
		le->ack_only = true;
		le->resume = LOCALIZE_IDLE;
		return localize_send_ack(le, sender, token->session, now);
	}
	localize_hold(le, token, sender);
	le->ack_only = false;
	return localize_send_ack(le, sender, token->session, now);
}

/* Any frame of this session from the anchor we passed the token to proves it took it, even if
 * its ACK was lost: it is already ranging (PING) or reporting (at the base station). */
static bool localize_passed(const struct localize_engine *le, const uint8_t *frame, size_t len)
{
	switch (proto_uwb_peek_type(frame, len)) {
	case PROTO_UWB_TYPE_PING:
		return true;
	case PROTO_UWB_TYPE_LOCALIZE_ACK: {
		struct proto_uwb_localize_ack m;
		return proto_uwb_localize_ack_decode(&m, frame, len) == UWBLOC_OK && m.session == le->token.session;
	}
	case PROTO_UWB_TYPE_ANCHOR_RANGE: {
		struct proto_uwb_anchor_range m;
		return proto_uwb_anchor_range_decode(&m, frame, len) == UWBLOC_OK && m.session == le->token.session;
	}
	case PROTO_UWB_TYPE_LOCALIZE_DONE: {
		struct proto_uwb_localize_done m;
		return proto_uwb_localize_done_decode(&m, frame, len) == UWBLOC_OK && m.session == le->token.session;
	}
	default:
		return false;
	}
}

uwbloc_time_us localize_engine_on_frame(struct localize_engine *le, const uint8_t *frame, size_t len,
					uwbloc_time_us now)
{
	if (le == NULL || frame == NULL)
		return UWBLOC_NEVER;
	struct proto_mac_header hdr;
	if (proto_uwb_peek_header(&hdr, frame, len) < 0 || hdr.pan_id != le->twr.cfg.pan_id ||
	    hdr.dst != le->twr.cfg.address) {
		le->count.ignored++;
		return localize_keep_listening(le);
	}
	if (proto_uwb_peek_type(frame, len) == PROTO_UWB_TYPE_LOCALIZE) {
		struct proto_uwb_localize token;
		if (proto_uwb_localize_decode(&token, frame, len) == UWBLOC_OK && localize_token_valid(&token))
			return localize_on_token(le, &token, hdr.src, now);
	} else if (le->state == LOCALIZE_WAIT_ACK && hdr.src == le->next && localize_passed(le, frame, len)) {
		/* the base station's pass is only the start: the sequence completes when it returns */
		le->completed = le->twr.cfg.address != le->token.base_addr;
		return localize_idle(le, LOCALIZE_OUTCOME_PASSED);
	}
	le->count.ignored++;
	return localize_keep_listening(le);
}

static uwbloc_time_us localize_on_sent(struct localize_engine *le, uwbloc_time_us now)
{
	switch (le->state) {
	case LOCALIZE_ACK_SENDING:
		if (now - le->ack_started < PROTO_PARAM_LOCALIZE_TX_TIMEOUT_US)
			le->ack_air_us = (uint32_t)(now - le->ack_started);
		return localize_after_ack(le, now);
	case LOCALIZE_REPORT_SENDING:
		le->count.reports++;
		return localize_pair_continue(le, now);
	case LOCALIZE_DONE_SENDING:
		return localize_pass_start(le, now);
	case LOCALIZE_TOKEN_SENDING:
		return localize_wait(le, LOCALIZE_WAIT_ACK, now + le->cfg.ack_timeout_us);
	default:
		return le->deadline;
	}
}

static uwbloc_time_us localize_on_timeout(struct localize_engine *le, uwbloc_time_us now)
{
	if (now < le->deadline)
		return le->deadline;
	switch (le->state) {
	case LOCALIZE_ACK_SENDING:
		return localize_after_ack(le, now);
	case LOCALIZE_SETTLE:
		return localize_turn_start(le, now);
	case LOCALIZE_GAP:
		return localize_range(le, now);
	case LOCALIZE_REPORT_SENDING: /* PACKET_SENT never came: the frame is gone either way */
		return localize_pair_continue(le, now);
	case LOCALIZE_DONE_SENDING:
		return localize_pass_start(le, now);
	case LOCALIZE_TOKEN_SENDING:
	case LOCALIZE_WAIT_ACK:
		return localize_ack_missing(le, now);
	default:
		return le->deadline;
	}
}

uwbloc_time_us localize_engine_on_event(struct localize_engine *le, enum radio_event ev, uwbloc_time_us now)
{
	if (le == NULL || le->state == LOCALIZE_IDLE)
		return UWBLOC_NEVER;
	if (le->state == LOCALIZE_RANGING) {
		uwbloc_time_us deadline = twr_initiator_on_event(&le->twr, ev, now);
		if (le->twr.state != TWR_INIT_DONE) {
			le->deadline = deadline;
			return deadline;
		}
		return localize_ranged(le, now);
	}
	switch (ev) {
	case RADIO_EVENT_PACKET_RECEIVED: {
		uint8_t frame[PROTO_UWB_MAX_SIZE];
		int len = le->radio.ops->rx_read(le->radio.user, frame, sizeof frame);
		if (len < 0) {
			le->count.ignored++;
			return localize_keep_listening(le);
		}
		return localize_engine_on_frame(le, frame, (size_t)len, now);
	}
	case RADIO_EVENT_PACKET_SENT:
		return localize_on_sent(le, now);
	case RADIO_EVENT_RX_TIMEOUT:
	case RADIO_EVENT_RX_FAILED:
		return localize_keep_listening(le);
	case RADIO_EVENT_TIMEOUT:
		return localize_on_timeout(le, now);
	case RADIO_EVENT_INIT:
	default:
		return le->deadline;
	}
}
