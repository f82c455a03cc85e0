/* The base-station role (build with ROLE=base): a DW1000 at PROTO_ADDR_BASE_STATION that
 * bridges the anchors' self-localization reports to the host over the serial link.
 *
 * What runs now: the UWB receiver, forwarding of uwb_anchor_range and uwb_localize_done frames
 * as serial_anchor_range and serial_localize_done, and the host's serial requests.
 * What does not yet: starting a self-localization round. The anchor-to-anchor engine (the
 * LOCALIZE token, seed 4.3.2) comes in a later issue; base_station_localize_start() is its
 * hook and refuses the request until then. */
#ifndef ANCHOR_BASE_STATION_H
#define ANCHOR_BASE_STATION_H

#include "host_link.h"
#include "uwbloc/dw1000.h"
#include "uwbloc/proto/proto_serial.h"

struct base_station {
	struct dw1000_dev *dw;
	struct host_link *link;
	uint8_t state; /* PROTO_BASE_STATE_* */
	uint32_t forwarded;
	uint32_t ignored; /* frames that are not for the base station */
};

int base_station_init(struct base_station *b, struct dw1000_dev *dw, struct host_link *link);
/* A radio event of the base's DW1000. */
void base_station_on_radio(struct base_station *b, enum radio_event ev);

/* HOOK for the self-localization engine (later issue): start a round as the host asked.
 * Returns UWBLOC_ERR_STATE for now, which the host receives as a serial_error. */
int base_station_localize_start(struct base_station *b, const struct proto_serial_start_localize *req);

#endif
