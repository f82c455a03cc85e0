/* The initiator's half of one DS-TWR exchange (seed fig. 2.2). Each step waits for a radio
 * event; a missing reply ends the exchange at the deadline as a failed ranging (0). */
#include "uwbloc/twr_initiator.h"

#include "uwbloc/proto/proto_uwb.h"
#include "uwbloc/twr.h"

/* A reading outside this span is garbage (a corrupted or foreign REPORT), not a distance. */
#define TWR_INIT_MIN_MM (-1000)
#define TWR_INIT_MAX_MM (200000)

int twr_initiator_init(struct twr_initiator *in, const struct twr_initiator_config *cfg,
		       struct radio radio)
{
	if (in == NULL || cfg == NULL || radio.ops == NULL)
		return UWBLOC_ERR_ARG;
	if (cfg->reply_timeout_us == 0u || cfg->antenna_delay_ticks > TWR_MAX_ANTENNA_DELAY ||
	    cfg->antenna_delay_ticks < -TWR_MAX_ANTENNA_DELAY)
		return UWBLOC_ERR_RANGE;
	*in = (struct twr_initiator){0};
	in->cfg = *cfg;
	in->radio = radio;
	in->state = TWR_INIT_IDLE;
	in->deadline = UWBLOC_NEVER;
	return UWBLOC_OK;
}

static uwbloc_time_us twr_initiator_finish(struct twr_initiator *in, int result, int32_t distance_mm)
{
	if (result != UWBLOC_OK) /* the next exchange starts from an idle radio (tx_start again) */
		(void)in->radio.ops->trx_off(in->radio.user);
	in->result = result;
	in->distance_mm = result == UWBLOC_OK ? distance_mm : 0;
	in->state = TWR_INIT_DONE;
	in->deadline = UWBLOC_NEVER;
	return UWBLOC_NEVER;
}

static struct proto_mac_header twr_initiator_header(const struct twr_initiator *in)
{
	return (struct proto_mac_header){
		.seq = in->seq, .pan_id = in->cfg.pan_id, .dst = in->target, .src = in->cfg.address,
	};
}

uwbloc_time_us twr_initiator_start(struct twr_initiator *in, uint16_t target, uwbloc_time_us now)
{
	if (in == NULL)
		return UWBLOC_NEVER;
	uint8_t frame[PROTO_UWB_PING_SIZE];
	in->target = target;
	in->seq++;
	in->result = UWBLOC_OK;
	in->distance_mm = 0;
	in->started_us = now;
	in->answered = false;
	struct proto_uwb_ping ping = {
		.hdr = twr_initiator_header(in),
		.slot = in->claim.slot, .slot_count = in->claim.slot_count, .phase_us = in->claim.phase_us,
	};
	int len = proto_uwb_ping_encode(&ping, frame, sizeof frame);
	if (len < 0)
		return twr_initiator_finish(in, len, 0);
	int err = in->radio.ops->tx_start(in->radio.user, frame, (size_t)len, RADIO_TX_RX_AFTER);
	if (err < 0)
		return twr_initiator_finish(in, UWBLOC_ERR_RADIO, 0);
	in->state = TWR_INIT_PING_SENDING;
	in->deadline = now + in->cfg.reply_timeout_us;
	return in->deadline;
}

/* Read the received frame and check it is `type` from our target, for us, in this exchange.
 * Returns the frame length, or a negative error for a frame to ignore. */
static int twr_initiator_read(struct twr_initiator *in, uint8_t type, uint8_t *frame, size_t cap)
{
	int len = in->radio.ops->rx_read(in->radio.user, frame, cap);
	if (len < 0)
		return len;
	struct proto_mac_header hdr;
	int err = proto_uwb_peek_header(&hdr, frame, (size_t)len);
	if (err < 0)
		return err;
	if (hdr.pan_id != in->cfg.pan_id || hdr.dst != in->cfg.address || hdr.src != in->target)
		return UWBLOC_ERR_ARG;
	if (proto_uwb_peek_type(frame, (size_t)len) != type || hdr.seq != in->seq)
		return UWBLOC_ERR_TYPE;
	return len;
}

/* The receiver stopped (a frame that was not the answer, an RX error or timeout): back on, or,
 * if the radio refuses, the exchange fails now rather than at its deadline. */
static uwbloc_time_us twr_initiator_keep_listening(struct twr_initiator *in)
{
	if (in->radio.ops->rx_start(in->radio.user) < 0)
		return twr_initiator_finish(in, UWBLOC_ERR_RADIO, 0);
	return in->deadline;
}

static uwbloc_time_us twr_initiator_on_answer(struct twr_initiator *in, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_ANSWER_SIZE + 1];
	int len = twr_initiator_read(in, PROTO_UWB_TYPE_ANSWER, frame, sizeof frame);
	struct proto_uwb_answer answer;
	if (len < 0 || proto_uwb_answer_decode(&answer, frame, (size_t)len) < 0)
		return twr_initiator_keep_listening(in); /* not ours */
	in->answered = true;
	in->answer = (struct tdma_claim){.slot_count = answer.slot_count, .phase_us = answer.phase_us};
	if (in->radio.ops->rx_timestamp(in->radio.user, &in->t4) < 0)
		return twr_initiator_finish(in, UWBLOC_ERR_RADIO, 0);
	struct proto_uwb_final final = {.hdr = twr_initiator_header(in)};
	len = proto_uwb_final_encode(&final, frame, sizeof frame);
	if (len < 0)
		return twr_initiator_finish(in, len, 0);
	if (in->radio.ops->tx_start(in->radio.user, frame, (size_t)len, RADIO_TX_RX_AFTER) < 0)
		return twr_initiator_finish(in, UWBLOC_ERR_RADIO, 0);
	in->state = TWR_INIT_FINAL_SENDING;
	in->deadline = now + in->cfg.reply_timeout_us; /* each wait has its own timeout, this one too */
	return in->deadline;
}

static uwbloc_time_us twr_initiator_on_report(struct twr_initiator *in)
{
	uint8_t frame[PROTO_UWB_REPORT_SIZE + 1];
	int len = twr_initiator_read(in, PROTO_UWB_TYPE_REPORT, frame, sizeof frame);
	struct proto_uwb_report report;
	if (len < 0 || proto_uwb_report_decode(&report, frame, (size_t)len) < 0)
		return twr_initiator_keep_listening(in);
	struct twr_intervals iv = {
		.round1 = twr_interval(in->t4, in->t1),
		.reply1 = report.treply1 & UWB_TS_MASK,
		.round2 = report.tround2 & UWB_TS_MASK,
		.reply2 = twr_interval(in->t5, in->t4),
	};
	int32_t mm = 0;
	int err = twr_distance_mm(&iv, in->cfg.antenna_delay_ticks, &mm);
	if (err < 0)
		return twr_initiator_finish(in, err, 0);
	if (mm < TWR_INIT_MIN_MM || mm > TWR_INIT_MAX_MM)
		return twr_initiator_finish(in, UWBLOC_ERR_RANGE, 0);
	/* Closer than the antenna-delay error: still a good reading, and 0 would mean "failed". */
	return twr_initiator_finish(in, UWBLOC_OK, mm > 0 ? mm : 1);
}

void twr_initiator_abort(struct twr_initiator *in)
{
	if (in != NULL && in->state != TWR_INIT_IDLE && in->state != TWR_INIT_DONE)
		(void)twr_initiator_finish(in, UWBLOC_ERR_TIMEOUT, 0);
}

uwbloc_time_us twr_initiator_on_event(struct twr_initiator *in, enum radio_event ev, uwbloc_time_us now)
{
	if (in == NULL)
		return UWBLOC_NEVER;
	if (in->state == TWR_INIT_IDLE || in->state == TWR_INIT_DONE)
		return UWBLOC_NEVER;
	if (now >= in->deadline)
		return twr_initiator_finish(in, UWBLOC_ERR_TIMEOUT, 0);

	switch (ev) {
	case RADIO_EVENT_PACKET_SENT:
		if (in->state == TWR_INIT_PING_SENDING) {
			if (in->radio.ops->tx_timestamp(in->radio.user, &in->t1) < 0)
				return twr_initiator_finish(in, UWBLOC_ERR_RADIO, 0);
			in->state = TWR_INIT_WAIT_ANSWER;
			in->deadline = now + in->cfg.reply_timeout_us;
		} else if (in->state == TWR_INIT_FINAL_SENDING) {
			if (in->radio.ops->tx_timestamp(in->radio.user, &in->t5) < 0)
				return twr_initiator_finish(in, UWBLOC_ERR_RADIO, 0);
			in->state = TWR_INIT_WAIT_REPORT;
			in->deadline = now + in->cfg.reply_timeout_us;
		}
		return in->deadline;
	case RADIO_EVENT_PACKET_RECEIVED:
		if (in->state == TWR_INIT_WAIT_ANSWER)
			return twr_initiator_on_answer(in, now);
		if (in->state == TWR_INIT_WAIT_REPORT)
			return twr_initiator_on_report(in);
		return in->deadline;
	case RADIO_EVENT_RX_TIMEOUT:
	case RADIO_EVENT_RX_FAILED:
		if (in->state == TWR_INIT_WAIT_ANSWER || in->state == TWR_INIT_WAIT_REPORT)
			return twr_initiator_keep_listening(in);
		return in->deadline;
	case RADIO_EVENT_INIT:
	case RADIO_EVENT_TIMEOUT:
	default:
		return in->deadline;
	}
}
