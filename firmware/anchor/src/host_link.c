#include "host_link.h"

#include "usart.h"

void host_link_init(struct host_link *link)
{
	serial_frame_rx_init(&link->rx);
	link->tx_frames = 0;
	link->tx_dropped = 0;
}

int host_link_poll(struct host_link *link, uint8_t *msg, size_t cap)
{
	uint8_t byte;
	while (usart_rx_pop(&byte)) {
		int n = serial_frame_rx_push(&link->rx, byte, msg, cap);
		if (n > 0)
			return n; /* the rest stays in the UART ring for the next call */
	}
	return 0;
}

int host_link_send(struct host_link *link, const uint8_t *msg, size_t len)
{
	uint8_t frame[SERIAL_FRAME_MAX];
	int n = serial_frame_encode(msg, len, frame, sizeof frame);
	if (n < 0)
		return n;
	if (!usart_tx_push(frame, (size_t)n)) {
		link->tx_dropped++;
		return UWBLOC_ERR_NOSPACE;
	}
	link->tx_frames++;
	return UWBLOC_OK;
}

int host_link_send_error(struct host_link *link, int code, uint8_t request_type)
{
	struct proto_serial_error e = {.code = (int16_t)code, .request_type = request_type};
	uint8_t msg[PROTO_SERIAL_ERROR_SIZE];
	int n = proto_serial_error_encode(&e, msg, sizeof msg);
	return n < 0 ? n : host_link_send(link, msg, (size_t)n);
}

uint32_t host_link_errors(const struct host_link *link)
{
	const struct serial_frame_stats *s = &link->rx.stats;
	return s->garbage + s->crc + s->truncated + s->oversized + s->unknown_type +
	       usart_stats().rx_overflows;
}
