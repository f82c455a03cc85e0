/* The responder's half of DS-TWR. It answers straight from the receive event; the tag's
 * asymmetric formula does not need a fixed reply time. */
#include "uwbloc/anchor_engine.h"

#include "uwbloc/address.h"
#include "uwbloc/proto/proto_uwb.h"
#include "uwbloc/twr.h"

void anchor_config_default(struct anchor_config *cfg, uint8_t id)
{
	if (cfg == NULL)
		return;
	*cfg = (struct anchor_config){.final_timeout_us = PROTO_PARAM_ANCHOR_FINAL_TIMEOUT_US};
	localize_config_default(&cfg->localize, address_anchor_of(id));
}

int anchor_engine_init(struct anchor_engine *a, const struct anchor_config *cfg, struct radio radio)
{
	if (a == NULL || cfg == NULL || radio.ops == NULL)
		return UWBLOC_ERR_ARG;
	if (cfg->final_timeout_us == 0u || !address_anchor_id(cfg->localize.twr.address, NULL))
		return UWBLOC_ERR_RANGE;
	*a = (struct anchor_engine){0};
	a->final_timeout_us = cfg->final_timeout_us;
	a->radio = radio;
	a->state = ANCHOR_LISTEN;
	a->deadline = UWBLOC_NEVER;
	return localize_engine_init(&a->localize, &cfg->localize, radio);
}

static uint16_t anchor_engine_address(const struct anchor_engine *a)
{
	return a->localize.twr.cfg.address;
}

static uint16_t anchor_engine_pan(const struct anchor_engine *a)
{
	return a->localize.twr.cfg.pan_id;
}

/* The radio refused: listen again at the retry deadline (the exchange, if any, is lost). */
static uwbloc_time_us anchor_engine_radio_failed(struct anchor_engine *a, uwbloc_time_us now)
{
	a->count.radio_errors++;
	a->state = ANCHOR_LISTEN;
	a->rx_down = true;
	a->deadline = now + PROTO_PARAM_RADIO_RETRY_US;
	return a->deadline;
}

/* Back to listening from any state: the receiver may still be on (WAIT4RESP after ANSWER, a
 * FINAL that never came), so it is switched off before it is switched on. */
static uwbloc_time_us anchor_engine_listen(struct anchor_engine *a, uwbloc_time_us now)
{
	if (radio_listen(a->radio) < 0)
		return anchor_engine_radio_failed(a, now);
	a->state = ANCHOR_LISTEN;
	a->rx_down = false;
	a->deadline = UWBLOC_NEVER;
	return UWBLOC_NEVER;
}

/* After a frame or an RX error the receiver is off: switch it on again, state unchanged. */
static uwbloc_time_us anchor_engine_keep_listening(struct anchor_engine *a, uwbloc_time_us now)
{
	if (a->radio.ops->rx_start(a->radio.user) < 0)
		return anchor_engine_radio_failed(a, now);
	return a->deadline;
}

static struct proto_mac_header anchor_engine_header(const struct anchor_engine *a)
{
	return (struct proto_mac_header){
		.seq = a->seq, .pan_id = anchor_engine_pan(a), .dst = a->peer, .src = anchor_engine_address(a),
	};
}

static uwbloc_time_us anchor_engine_on_ping(struct anchor_engine *a, const struct proto_uwb_ping *ping,
					    uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_ANSWER_SIZE];
	uwb_ts t2;
	a->count.pings++;
	if (a->radio.ops->rx_timestamp(a->radio.user, &t2) < 0) {
		a->count.radio_errors++;
		a->state = ANCHOR_LISTEN;
		a->deadline = UWBLOC_NEVER;
		return anchor_engine_keep_listening(a, now);
	}
	struct tdma_claim claim = {.slot = ping->slot, .slot_count = ping->slot_count, .phase_us = ping->phase_us};
	uint32_t phase_us;
	if (tdma_schedule_judge(&a->tdma, &claim, t2, now, &phase_us) == TDMA_VERDICT_REFUSE) {
		a->count.out_of_slot++; /* an exchange under way (its FINAL may still come) goes on */
		return anchor_engine_keep_listening(a, now);
	}
	a->t2 = t2;
	a->peer = ping->hdr.src;
	a->seq = ping->hdr.seq;
	struct proto_uwb_answer answer = {
		.hdr = anchor_engine_header(a),
		.slot_count = claim.slot_count > 0u ? a->tdma.slot_count : 0u, .phase_us = phase_us,
	};
	int len = proto_uwb_answer_encode(&answer, frame, sizeof frame);
	if (len < 0 || a->radio.ops->tx_start(a->radio.user, frame, (size_t)len, RADIO_TX_RX_AFTER) < 0) {
		a->count.radio_errors++;
		return anchor_engine_listen(a, now);
	}
	a->state = ANCHOR_ANSWER_SENDING;
	a->deadline = now + a->final_timeout_us;
	return a->deadline;
}

static uwbloc_time_us anchor_engine_on_final(struct anchor_engine *a, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_REPORT_SIZE];
	uwb_ts t6;
	if (a->radio.ops->rx_timestamp(a->radio.user, &t6) < 0) {
		a->count.radio_errors++;
		return anchor_engine_listen(a, now);
	}
	struct proto_uwb_report report = {
		.hdr = anchor_engine_header(a),
		.treply1 = twr_interval(a->t3, a->t2),
		.tround2 = twr_interval(t6, a->t3),
	};
	int len = proto_uwb_report_encode(&report, frame, sizeof frame);
	if (len < 0 || a->radio.ops->tx_start(a->radio.user, frame, (size_t)len, 0u) < 0) {
		a->count.radio_errors++;
		return anchor_engine_listen(a, now);
	}
	a->state = ANCHOR_REPORT_SENDING;
	a->deadline = now + a->final_timeout_us;
	return a->deadline;
}

static uwbloc_time_us anchor_engine_on_frame(struct anchor_engine *a, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_MAX_SIZE]; /* room for any frame an anchor may be sent */
	int len = a->radio.ops->rx_read(a->radio.user, frame, sizeof frame);
	struct proto_mac_header hdr;
	if (len < 0 || proto_uwb_peek_header(&hdr, frame, (size_t)len) < 0 ||
	    hdr.pan_id != anchor_engine_pan(a) || hdr.dst != anchor_engine_address(a)) {
		a->count.ignored++;
		if (a->radio.ops->rx_start(a->radio.user) < 0) {
			a->count.radio_errors++;
			if (!localize_engine_active(&a->localize))
				return anchor_engine_radio_failed(a, now);
		}
		/* whoever waits keeps its deadline: the token's timeouts must not get lost */
		return localize_engine_active(&a->localize) ? a->localize.deadline : a->deadline;
	}
	int type = proto_uwb_peek_type(frame, (size_t)len);
	bool token = type == PROTO_UWB_TYPE_LOCALIZE || type == PROTO_UWB_TYPE_LOCALIZE_ACK;
	if (localize_engine_active(&a->localize) || (token && a->state == ANCHOR_LISTEN)) {
		uwbloc_time_us deadline = localize_engine_on_frame(&a->localize, frame, (size_t)len, now);
		if (localize_engine_active(&a->localize))
			return deadline;
		/* The token is passed on (a PING of the new holder proves it: answer that PING too). */
		if (type != PROTO_UWB_TYPE_PING)
			return anchor_engine_listen(a, now);
	}
	if (type == PROTO_UWB_TYPE_PING) {
		struct proto_uwb_ping ping;
		if (proto_uwb_ping_decode(&ping, frame, (size_t)len) == UWBLOC_OK)
			return anchor_engine_on_ping(a, &ping, now);
	} else if (type == PROTO_UWB_TYPE_FINAL && a->state == ANCHOR_WAIT_FINAL &&
		   hdr.src == a->peer && hdr.seq == a->seq) {
		struct proto_uwb_final final;
		if (proto_uwb_final_decode(&final, frame, (size_t)len) == UWBLOC_OK)
			return anchor_engine_on_final(a, now);
	}
	a->count.ignored++;
	return anchor_engine_keep_listening(a, now);
}

uwbloc_time_us anchor_engine_on_event(struct anchor_engine *a, enum radio_event ev, uwbloc_time_us now)
{
	if (a == NULL)
		return UWBLOC_NEVER;
	if (localize_engine_active(&a->localize)) {
		/* Holding or passing the token: the localize engine's exchanges own the radio, and
		 * the frames it does not own are sorted by anchor_engine_on_frame(). */
		if (ev == RADIO_EVENT_PACKET_RECEIVED && !localize_engine_owns_rx(&a->localize))
			return anchor_engine_on_frame(a, now);
		uwbloc_time_us deadline = localize_engine_on_event(&a->localize, ev, now);
		if (localize_engine_active(&a->localize))
			return deadline;
		return anchor_engine_listen(a, now);
	}
	if (now >= a->deadline) {
		/* A FINAL or PACKET_SENT that never came, or a receiver the radio refused to start. */
		if (a->state != ANCHOR_LISTEN)
			a->count.timeouts++;
		if (ev != RADIO_EVENT_PACKET_RECEIVED)
			return anchor_engine_listen(a, now);
		/* a frame came as the wait ended: the receiver is off, and the frame is read below */
		a->state = ANCHOR_LISTEN;
		a->rx_down = false;
		a->deadline = UWBLOC_NEVER;
	}
	switch (ev) {
	case RADIO_EVENT_INIT:
		return anchor_engine_listen(a, now);
	case RADIO_EVENT_PACKET_RECEIVED:
		return anchor_engine_on_frame(a, now);
	case RADIO_EVENT_PACKET_SENT:
		if (a->state == ANCHOR_ANSWER_SENDING) {
			if (a->radio.ops->tx_timestamp(a->radio.user, &a->t3) < 0) {
				a->count.radio_errors++;
				return anchor_engine_listen(a, now);
			}
			a->state = ANCHOR_WAIT_FINAL;
			return a->deadline;
		}
		if (a->state == ANCHOR_REPORT_SENDING) {
			a->count.reports++;
			return anchor_engine_listen(a, now);
		}
		return a->deadline;
	case RADIO_EVENT_RX_TIMEOUT:
	case RADIO_EVENT_RX_FAILED:
		return anchor_engine_keep_listening(a, now);
	case RADIO_EVENT_TIMEOUT:
	default:
		return a->deadline;
	}
}
