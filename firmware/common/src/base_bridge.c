/* The base station between the host's serial link and the anchors' self-localization. */
#include "uwbloc/base_bridge.h"

static unsigned base_bridge_popcount(uint16_t v)
{
	unsigned n = 0u;
	for (; v != 0u; v = (uint16_t)(v & (v - 1u)))
		n++;
	return n;
}

int base_bridge_init(struct base_bridge *b, const struct base_bridge_config *cfg, struct radio radio,
		     struct base_sink sink)
{
	if (b == NULL || cfg == NULL || radio.ops == NULL || sink.send == NULL)
		return UWBLOC_ERR_ARG;
	*b = (struct base_bridge){0};
	b->cfg = *cfg;
	if (b->cfg.silence_margin_us == 0u)
		b->cfg.silence_margin_us = BASE_BRIDGE_DEFAULT_SILENCE_US;
	b->radio = radio;
	b->sink = sink;
	b->state = PROTO_BASE_STATE_IDLE;
	b->deadline = UWBLOC_NEVER;
	return localize_engine_init(&b->token, &b->cfg.token, radio);
}

uwbloc_time_us base_bridge_deadline(const struct base_bridge *b)
{
	return b != NULL ? b->deadline : UWBLOC_NEVER;
}

static uwbloc_time_us base_bridge_update_deadline(struct base_bridge *b)
{
	uwbloc_time_us d = localize_engine_active(&b->token) ? b->token.deadline : UWBLOC_NEVER;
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
				  uint8_t final)
{
	uint8_t msg[PROTO_SERIAL_LOCALIZE_DONE_SIZE];
	struct proto_serial_localize_done d = {
		.session = b->session, .anchor = anchor, .answered_mask = answered,
		.missing_mask = missing, .final = final,
	};
	base_bridge_send(b, msg, proto_serial_localize_done_encode(&d, msg, sizeof msg));
}

static void base_bridge_finish(struct base_bridge *b, uint8_t anchor, uint16_t answered)
{
	base_bridge_send_done(b, anchor, answered, (uint16_t)(b->anchor_mask & ~answered), 1u);
	b->state = PROTO_BASE_STATE_IDLE;
}

int base_bridge_start(struct base_bridge *b, const struct proto_serial_start_localize *req, uwbloc_time_us now)
{
	if (b == NULL || req == NULL)
		return UWBLOC_ERR_ARG;
	if (b->state != PROTO_BASE_STATE_IDLE || localize_engine_active(&b->token))
		return UWBLOC_ERR_STATE;
	if (req->anchor_mask == 0u || req->pair_timeout_ms == 0u || req->rangings == 0u)
		return UWBLOC_ERR_RANGE;
	struct proto_uwb_localize token = {
		.session = req->session, .rangings = req->rangings, .anchor_mask = req->anchor_mask,
		.base_addr = b->cfg.token.twr.address, .pair_timeout_ms = req->pair_timeout_ms,
	};
	int err = localize_engine_begin(&b->token, &token, now);
	if (err < 0)
		return err;
	/* A healthy sequence is silent at the base at most while one holder ranges absent anchors
	 * (a pair timeout each) or tries to pass the token to them (tries x ack timeout each). */
	const struct localize_config *c = &b->token.cfg;
	uint32_t per_anchor = (uint32_t)req->pair_timeout_ms * 1000u + (uint32_t)c->token_tries * c->ack_timeout_us;
	b->silence_us = base_bridge_popcount(req->anchor_mask) * per_anchor + b->cfg.silence_margin_us;
	b->session = req->session;
	b->anchor_mask = req->anchor_mask;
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
		uint16_t last = b->token.sender;
		base_bridge_finish(b, localize_anchor_bit(last) != 0u ? (uint8_t)last : 0u, b->token.token.done_mask);
	}
}

static bool base_bridge_session_frame(const struct base_bridge *b, uint8_t session)
{
	return b->state == PROTO_BASE_STATE_LOCALIZING && session == b->session;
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
			base_bridge_send_done(b, d.anchor, d.answered_mask, d.missing_mask, 0u);
			b->heard_mask |= localize_anchor_bit(d.anchor);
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
	    hdr.pan_id != b->cfg.token.twr.pan_id || hdr.dst != b->cfg.token.twr.address) {
		b->count.ignored++;
		b->radio.ops->rx_start(b->radio.user); /* half duplex: a frame came, so we are not sending */
		return;
	}
	b->count.uwb_rx++;
	base_bridge_forward(b, frame, (size_t)len, now);
	if (!localize_engine_active(&b->token))
		b->radio.ops->rx_start(b->radio.user);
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
		base_bridge_finish(b, 0u, b->heard_mask);
	}
	switch (ev) {
	case RADIO_EVENT_INIT:
		b->radio.ops->rx_start(b->radio.user);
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
			b->radio.ops->rx_start(b->radio.user);
		break;
	case RADIO_EVENT_PACKET_SENT:
	case RADIO_EVENT_TIMEOUT:
	default:
		if (localize_engine_active(&b->token))
			(void)localize_engine_on_event(&b->token, ev, now);
		break;
	}
	base_bridge_check_end(b);
	if (was_active && !localize_engine_active(&b->token))
		b->radio.ops->rx_start(b->radio.user); /* back to listening once the token is out */
	return base_bridge_update_deadline(b);
}
