#include "uwbloc/serial_frame.h"

#include "uwbloc/crc16.h"

uint16_t serial_frame_crc(const uint8_t *msg, size_t len, uint8_t crc_extra)
{
	uint16_t crc = crc16_ccitt_false_update(CRC16_CCITT_FALSE_INIT, msg, len);
	return crc16_ccitt_false_update(crc, &crc_extra, 1);
}

/* Size and crc_extra of the message msg[0..len) claims to be, or why it cannot be framed. */
static int serial_frame_check_message(const uint8_t *msg, size_t len, uint8_t *crc_extra)
{
	if (len < 1)
		return UWBLOC_ERR_SHORT;
	int size = proto_serial_message_size(msg[0]);
	int extra = proto_serial_crc_extra(msg[0]);
	if (size < 0 || extra < 0)
		return UWBLOC_ERR_TYPE;
	if (len < (size_t)size)
		return UWBLOC_ERR_SHORT;
	if (len > (size_t)size)
		return UWBLOC_ERR_LONG;
	*crc_extra = (uint8_t)extra;
	return UWBLOC_OK;
}

int serial_frame_encode(const uint8_t *msg, size_t len, uint8_t *out, size_t cap)
{
	uint8_t payload[SERIAL_FRAME_PAYLOAD_MAX];
	uint8_t extra = 0;

	if (msg == NULL || out == NULL)
		return UWBLOC_ERR_ARG;
	int rc = serial_frame_check_message(msg, len, &extra);
	if (rc < 0)
		return rc;
	if (len + PROTO_SERIAL_TRAILER_SIZE > sizeof payload)
		return UWBLOC_ERR_LONG;
	if (cap < 1)
		return UWBLOC_ERR_NOSPACE;
	memcpy(payload, msg, len);
	uint16_t crc = serial_frame_crc(msg, len, extra);
	payload[len] = (uint8_t)crc;
	payload[len + 1] = (uint8_t)(crc >> 8);
	int n = cobs_encode(payload, len + PROTO_SERIAL_TRAILER_SIZE, out, cap - 1u);
	if (n < 0)
		return n;
	out[n] = 0;
	return n + 1;
}

void serial_frame_rx_init(struct serial_frame_rx *rx)
{
	if (rx == NULL)
		return;
	memset(rx, 0, sizeof *rx);
}

/* A whole frame (without terminator) is in rx->buf: decode, check, deliver. */
static int serial_frame_rx_finish(struct serial_frame_rx *rx, uint8_t *msg, size_t cap)
{
	int n = cobs_decode(rx->buf, rx->len, rx->buf, sizeof rx->buf);
	if (n < 0) {
		rx->stats.garbage++;
		return UWBLOC_ERR_FRAMING;
	}
	size_t len = (size_t)n;
	if (len < 1u + PROTO_SERIAL_TRAILER_SIZE) {
		rx->stats.truncated++;
		return UWBLOC_ERR_SHORT;
	}
	int size = proto_serial_message_size(rx->buf[0]);
	int extra = proto_serial_crc_extra(rx->buf[0]);
	if (size < 0 || extra < 0) {
		rx->stats.unknown_type++;
		return UWBLOC_ERR_TYPE;
	}
	len -= PROTO_SERIAL_TRAILER_SIZE;
	uint16_t got = (uint16_t)(rx->buf[len] | (rx->buf[len + 1] << 8));
	if (serial_frame_crc(rx->buf, len, (uint8_t)extra) != got) {
		rx->stats.crc++;
		return UWBLOC_ERR_CRC;
	}
	/* A good CRC over a wrong length means a peer with a broken encoder, not line noise. */
	if (len < (size_t)size) {
		rx->stats.truncated++;
		return UWBLOC_ERR_SHORT;
	}
	if (len > (size_t)size) {
		rx->stats.oversized++;
		return UWBLOC_ERR_LONG;
	}
	if (len > cap) {
		rx->stats.oversized++;
		return UWBLOC_ERR_NOSPACE;
	}
	memcpy(msg, rx->buf, len);
	rx->stats.frames++;
	return (int)len;
}

int serial_frame_rx_push(struct serial_frame_rx *rx, uint8_t byte, uint8_t *msg, size_t cap)
{
	if (rx == NULL || msg == NULL)
		return UWBLOC_ERR_ARG;
	if (byte != 0) {
		if (rx->dropping)
			return 0;
		if (rx->len >= sizeof rx->buf) {
			/* Counted once; the rest of this frame is skipped up to its terminator. */
			rx->stats.oversized++;
			rx->dropping = true;
			rx->len = 0;
			return UWBLOC_ERR_LONG;
		}
		rx->buf[rx->len++] = byte;
		return 0;
	}
	/* 0x00 ends a frame: whatever happens to it, the next byte starts a fresh one. */
	if (rx->dropping) {
		rx->dropping = false;
		return 0;
	}
	if (rx->len == 0)
		return 0; /* empty frame: idle line, or a sender flushing the receiver */
	int rc = serial_frame_rx_finish(rx, msg, cap);
	rx->len = 0;
	return rc;
}
