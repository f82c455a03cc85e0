#include "base_station.h"

#include "uwbloc/proto/proto_uwb.h"

int base_station_init(struct base_station *b, struct dw1000_dev *dw, struct host_link *link)
{
	*b = (struct base_station){.dw = dw, .link = link, .state = PROTO_BASE_STATE_IDLE};
	return dw1000_rx_enable(dw, 0u);
}

static void base_station_forward(struct base_station *b, const uint8_t *frame, size_t len)
{
	uint8_t msg[PROTO_SERIAL_LARGEST_SIZE];
	int n = UWBLOC_ERR_TYPE;
	int type = len > PROTO_UWB_TYPE_OFFSET ? frame[PROTO_UWB_TYPE_OFFSET] : -1;
	if (type == PROTO_UWB_TYPE_ANCHOR_RANGE) {
		struct proto_uwb_anchor_range r;
		if (proto_uwb_anchor_range_decode(&r, frame, len) == UWBLOC_OK &&
		    r.hdr.dst == PROTO_ADDR_BASE_STATION && r.hdr.pan_id == PROTO_PAN_ID) {
			struct proto_serial_anchor_range s = {
				.session = r.session, .initiator = r.initiator, .responder = r.responder,
				.index = r.index, .distance_mm = r.distance_mm,
			};
			n = proto_serial_anchor_range_encode(&s, msg, sizeof msg);
		}
	} else if (type == PROTO_UWB_TYPE_LOCALIZE_DONE) {
		struct proto_uwb_localize_done d;
		if (proto_uwb_localize_done_decode(&d, frame, len) == UWBLOC_OK &&
		    d.hdr.dst == PROTO_ADDR_BASE_STATION && d.hdr.pan_id == PROTO_PAN_ID) {
			/* final = 1 is the self-localization engine's call (it knows when every anchor
			 * has had its turn); until it exists every report is an intermediate one. */
			struct proto_serial_localize_done s = {
				.session = d.session, .anchor = d.anchor, .answered_mask = d.answered_mask,
				.missing_mask = d.missing_mask, .final = 0u,
			};
			n = proto_serial_localize_done_encode(&s, msg, sizeof msg);
		}
	}
	if (n > 0 && host_link_send(b->link, msg, (size_t)n) == UWBLOC_OK)
		b->forwarded++;
	else
		b->ignored++;
}

void base_station_on_radio(struct base_station *b, enum radio_event ev)
{
	if (ev == RADIO_EVENT_PACKET_RECEIVED) {
		uint8_t frame[PROTO_UWB_MAX_SIZE];
		int len = dw1000_rx_read(b->dw, frame, sizeof frame);
		if (len > 0)
			base_station_forward(b, frame, (size_t)len);
	}
	/* Received, failed, timed out or sent: the base listens again in every case. */
	if (ev != RADIO_EVENT_TIMEOUT)
		(void)dw1000_rx_enable(b->dw, 0u);
}

int base_station_localize_start(struct base_station *b, const struct proto_serial_start_localize *req)
{
	(void)b;
	(void)req;
	return UWBLOC_ERR_STATE;
}
