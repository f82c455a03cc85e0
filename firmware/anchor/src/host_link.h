/* The base station's "USB serial" link to the host (the ST-LINK virtual COM port): the core's
 * COBS + CRC framing (uwbloc/serial_frame.h) over USART2. Anchors run it too, so a host can ask
 * any unit for its status. */
#ifndef ANCHOR_HOST_LINK_H
#define ANCHOR_HOST_LINK_H

#include "uwbloc/serial_frame.h"

struct host_link {
	struct serial_frame_rx rx;
	uint32_t tx_frames;
	uint32_t tx_dropped;
};

void host_link_init(struct host_link *link);
/* Feed the bytes the UART has received. Returns the length of one complete, checked message
 * ([type][fields]) copied to msg, or 0 when none is complete yet. */
int host_link_poll(struct host_link *link, uint8_t *msg, size_t cap);
/* Frame and queue one encoded serial message; never blocks (UWBLOC_ERR_NOSPACE when the
 * UART's transmit ring is full: the host will ask again). */
int host_link_send(struct host_link *link, const uint8_t *msg, size_t len);
int host_link_send_error(struct host_link *link, int code, uint8_t request_type);
/* Frames dropped on the way in (COBS, CRC, length, type) plus bytes the UART lost. */
uint32_t host_link_errors(const struct host_link *link);

#endif
