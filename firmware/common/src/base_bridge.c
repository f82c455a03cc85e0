/* The base station between the host's serial link and the anchors' self-localization. */
#include "uwbloc/base_bridge.h"

#include "uwbloc/address.h"

void base_bridge_config_default(struct base_bridge_config *cfg)
{
	if (cfg == NULL)
		return;
	*cfg = (struct base_bridge_config){.silence_margin_us = PROTO_PARAM_BASE_SILENCE_MARGIN_US};
	localize_config_default(&cfg->token, PROTO_ADDR_BASE_STATION);
}

int base_bridge_init(struct base_bridge *b, const struct base_bridge_config *cfg, struct radio radio,
		     struct base_sink sink)
{
	if (b == NULL || cfg == NULL || radio.ops == NULL || sink.send == NULL)
		return UWBLOC_ERR_ARG;
	*b = (struct base_bridge){0};
	b->silence_margin_us = cfg->silence_margin_us;
	b->radio = radio;
	b->sink = sink;
	b->state = PROTO_BASE_STATE_IDLE;
	b->deadline = UWBLOC_NEVER;
	b->rx_retry = UWBLOC_NEVER;
	return localize_engine_init(&b->token, &cfg->token, radio);
}

/* Listen again (fresh: the receiver may still be on after the token's last transmission); if
 * the radio refuses, try again after PROTO_PARAM_RADIO_RETRY_US rather than stay deaf. */
static void base_bridge_listen(struct base_bridge *b, bool fresh, uwbloc_time_us now)
{
	int err = fresh ? radio_listen(b->radio) : b->radio.ops->rx_start(b->radio.user);
	if (err < 0) {
		b->count.radio_errors++;
		b->rx_retry = now + PROTO_PARAM_RADIO_RETRY_US;
	} else {
		b->rx_retry = UWBLOC_NEVER;
	}
}

uwbloc_time_us base_bridge_deadline(const struct base_bridge *b)
{
	return b != NULL ? b->deadline : UWBLOC_NEVER;
}

static uwbloc_time_us base_bridge_update_deadline(struct base_bridge *b)
{
	uwbloc_time_us d = localize_engine_active(&b->token) ? b->token.deadline : b->rx_retry;
	if (b->state == PROTO_BASE_STATE_LOCALIZING && b->watchdog < d)
		d = b->watchdog;
	b->deadline = d;
	return d;
}

static void base_bridge_send(struct base_bridge *b, const uint8_t *msg, int len)
{
	if (len > 0 && b->sink.send(b->sink.user, msg, (size_t)len) == 0)
		b->count.forwarded++;
	else
		b->count.sink_errors++;
}

static void base_bridge_send_done(struct base_bridge *b, uint8_t anchor, uint16_t answered, uint16_t missing,
				  uint8_t end)
{
	uint8_t msg[PROTO_SERIAL_LOCALIZE_DONE_SIZE];
	struct proto_serial_localize_done d = {
		.session = b->session, .anchor = anchor, .answered_mask = answered,
		.missing_mask = missing, .end = end,
	};
	base_bridge_send(b, msg, proto_serial_localize_done_encode(&d, msg, sizeof msg));
}

static void base_bridge_finish(struct base_bridge *b, uint8_t end, uint8_t anchor, uint16_t answered)
{
	uint16_t all = (uint16_t)((1u << b->anchor_count) - 1u);
	base_bridge_send_done(b, anchor, answered, (uint16_t)(all & ~answered), end);
	b->state = PROTO_BASE_STATE_IDLE;
}

int base_bridge_start(struct base_bridge *b, const struct proto_serial_start_localize *req, uwbloc_time_us now)
{
	if (b == NULL || req == NULL)
		return UWBLOC_ERR_ARG;
	if (b->state != PROTO_BASE_STATE_IDLE || localize_engine_active(&b->token))
		return UWBLOC_ERR_STATE;
	if (proto_serial_start_localize_check(req) != UWBLOC_OK)
		return UWBLOC_ERR_RANGE;
	struct proto_uwb_localize token = {
		.session = req->session, .rangings = req->rangings, .anchor_count = req->anchor_count,
		.base_addr = b->token.twr.cfg.address, .pair_timeout_ms = req->pair_timeout_ms,
	};
	for (uint8_t i = 0; i < req->anchor_count; i++)
		token.anchor_ids[i] = req->anchor_ids[i];
	int err = localize_engine_begin(&b->token, &token, now);
	if (err < 0)
		return err;
	/* A healthy sequence is silent at the base at most while one holder ranges absent anchors
	 * (a pair timeout each) or tries to pass the token to them (tries x ack timeout each). In
	 * 64 bits: 16 anchors x (65 s + 255 x 4295 s) fit easily, 32 bits would wrap. */
	const struct localize_timing *c = &b->token.cfg;
	uwbloc_time_us per_anchor = (uwbloc_time_us)req->pair_timeout_ms * 1000u +
				    (uwbloc_time_us)c->token_tries * c->ack_timeout_us;
	b->silence_us = (uwbloc_time_us)req->anchor_count * per_anchor + b->silence_margin_us;
	b->session = req->session;
	b->anchor_count = req->anchor_count;
	b->heard_mask = 0u;
	b->state = PROTO_BASE_STATE_LOCALIZING;
	b->watchdog = now + b->silence_us;
	b->count.sessions++;
	(void)base_bridge_update_deadline(b);
	return UWBLOC_OK;
}

/* The token came back: the sequence is over, every anchor either held it or was skipped. */
static void base_bridge_check_end(struct base_bridge *b)
{
	if (b->state != PROTO_BASE_STATE_LOCALIZING || localize_engine_active(&b->token))
		return;
	if (b->token.outcome == LOCALIZE_OUTCOME_COMPLETE && b->token.last_session == b->session) {
		uint8_t last = 0u;
		(void)address_anchor_id(b->token.sender, &last);
		base_bridge_finish(b, PROTO_LOCALIZE_END_COMPLETE, last, b->token.token.done_mask);
	}
}

static bool base_bridge_session_frame(const struct base_bridge *b, uint8_t session)
{
	return b->state == PROTO_BASE_STATE_LOCALIZING && session == b->session;
}

/* The list bit of anchor `id` in the session (0 if it is not one of the session's anchors). */
static uint16_t base_bridge_bit_of(const struct base_bridge *b, uint8_t id)
{
	for (uint8_t i = 0; i < b->anchor_count; i++)
		if (b->token.token.anchor_ids[i] == id)
			return localize_bit(i);
	return 0u;
}

static void base_bridge_forward(struct base_bridge *b, const uint8_t *frame, size_t len, uwbloc_time_us now)
{
	int type = proto_uwb_peek_type(frame, len);
	bool ours = false;
	if (type == PROTO_UWB_TYPE_ANCHOR_RANGE) {
		struct proto_uwb_anchor_range r;
		if (proto_uwb_anchor_range_decode(&r, frame, len) == UWBLOC_OK && base_bridge_session_frame(b, r.session)) {
			uint8_t msg[PROTO_SERIAL_ANCHOR_RANGE_SIZE];
			struct proto_serial_anchor_range s = {
				.session = r.session, .initiator = r.initiator, .responder = r.responder,
				.index = r.index, .distance_mm = r.distance_mm,
			};
			base_bridge_send(b, msg, proto_serial_anchor_range_encode(&s, msg, sizeof msg));
			ours = true;
		}
	} else if (type == PROTO_UWB_TYPE_LOCALIZE_DONE) {
		struct proto_uwb_localize_done d;
		if (proto_uwb_localize_done_decode(&d, frame, len) == UWBLOC_OK && base_bridge_session_frame(b, d.session)) {
			base_bridge_send_done(b, d.anchor, d.answered_mask, d.missing_mask, PROTO_LOCALIZE_END_TURN);
			b->heard_mask |= base_bridge_bit_of(b, d.anchor);
			ours = true;
		}
	} else if (type == PROTO_UWB_TYPE_LOCALIZE || type == PROTO_UWB_TYPE_LOCALIZE_ACK) {
		struct proto_uwb_localize t;
		struct proto_uwb_localize_ack a;
		uint8_t session = 0u;
		bool ok = type == PROTO_UWB_TYPE_LOCALIZE ? proto_uwb_localize_decode(&t, frame, len) == UWBLOC_OK
							  : proto_uwb_localize_ack_decode(&a, frame, len) == UWBLOC_OK;
		if (ok)
			session = type == PROTO_UWB_TYPE_LOCALIZE ? t.session : a.session;
		/* The returned token is also accepted after the end, to acknowledge a repeat of it. */
		ours = ok && session == b->session && b->count.sessions > 0u;
	}
	if (!ours) {
		b->count.ignored++;
		if (!localize_engine_active(&b->token))
			return;
	}
	if (b->state == PROTO_BASE_STATE_LOCALIZING)
		b->watchdog = now + b->silence_us;
	/* The token engine sees every frame of the session: the token's return, ACKs, and the
	 * reports of the anchor it passed the token to (proof it was taken). */
	(void)localize_engine_on_frame(&b->token, frame, len, now);
}

static void base_bridge_on_frame(struct base_bridge *b, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_MAX_SIZE];
	int len = b->radio.ops->rx_read(b->radio.user, frame, sizeof frame);
	struct proto_mac_header hdr;
	if (len < 0 || proto_uwb_peek_header(&hdr, frame, (size_t)len) < 0 ||
	    hdr.pan_id != b->token.twr.cfg.pan_id || hdr.dst != b->token.twr.cfg.address) {
		b->count.ignored++;
		base_bridge_listen(b, false, now); /* half duplex: a frame came, so we are not sending */
		return;
	}
	b->count.uwb_rx++;
	base_bridge_forward(b, frame, (size_t)len, now);
	if (!localize_engine_active(&b->token))
		base_bridge_listen(b, false, now);
}

uwbloc_time_us base_bridge_on_event(struct base_bridge *b, enum radio_event ev, uwbloc_time_us now)
{
	if (b == NULL)
		return UWBLOC_NEVER;
	bool was_active = localize_engine_active(&b->token);
	if (b->state == PROTO_BASE_STATE_LOCALIZING && now >= b->watchdog) {
		/* The token is lost (or its last holder cannot reach us): end with what was heard. */
		b->count.gave_up++;
		b->token.state = LOCALIZE_IDLE;
		b->token.outcome = LOCALIZE_OUTCOME_LOST;
		b->token.deadline = UWBLOC_NEVER;
		base_bridge_finish(b, PROTO_LOCALIZE_END_GAVE_UP, 0u, b->heard_mask);
	}
	switch (ev) {
	case RADIO_EVENT_INIT:
		base_bridge_listen(b, true, now);
		break;
	case RADIO_EVENT_PACKET_RECEIVED:
		if (localize_engine_owns_rx(&b->token)) /* never: the base station ranges nothing */
			(void)localize_engine_on_event(&b->token, ev, now);
		else
			base_bridge_on_frame(b, now);
		break;
	case RADIO_EVENT_RX_TIMEOUT:
	case RADIO_EVENT_RX_FAILED:
		if (localize_engine_active(&b->token))
			(void)localize_engine_on_event(&b->token, ev, now);
		else
			base_bridge_listen(b, false, now);
		break;
	case RADIO_EVENT_TIMEOUT:
		if (localize_engine_active(&b->token))
			(void)localize_engine_on_event(&b->token, ev, now);
		else if (now >= b->rx_retry)
			base_bridge_listen(b, true, now);
		break;
	case RADIO_EVENT_PACKET_SENT:
	default:
		if (localize_engine_active(&b->token))
			(void)localize_engine_on_event(&b->token, ev, now);
		break;
	}
	base_bridge_check_end(b);
	if (was_active && !localize_engine_active(&b->token))
		base_bridge_listen(b, true, now); /* back to listening once the token is out */
	return base_bridge_update_deadline(b);
}
