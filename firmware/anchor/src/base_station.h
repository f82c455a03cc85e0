/* The base-station role (build with ROLE=base): the core's base bridge (uwbloc/base_bridge.h)
 * on this board's DW1000 and serial link. The bridge starts a self-localization sequence when
 * the host asks (serial_start_localize), forwards the anchors' reports as serial frames, and
 * ends the session with a final serial_localize_done (seed 4.3.2). */
#ifndef ANCHOR_BASE_STATION_H
#define ANCHOR_BASE_STATION_H

#include "host_link.h"
#include "uwbloc/base_bridge.h"
#include "uwbloc/dw1000.h"

struct base_station {
	struct base_bridge bridge;
	struct host_link *link;
};

int base_station_init(struct base_station *b, struct dw1000_dev *dw, struct host_link *link, uwbloc_time_us now);

#endif
