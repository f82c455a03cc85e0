/* Serial framing between the base station and the host (spec link `serial`):
 *   frame = COBS([type][fields][crc16 LE]) 0x00
 * crc16 is CRC-16/CCITT-FALSE over type and fields followed by the message's crc_extra byte
 * (MAVLink's trick): two ends built from different specs reject each other's frames.
 * The receiver takes one byte at a time, resynchronises on every 0x00, and counts what it
 * drops; all its state is in struct serial_frame_rx. */
#ifndef UWBLOC_SERIAL_FRAME_H
#define UWBLOC_SERIAL_FRAME_H

#include "uwbloc/cobs.h"
#include "uwbloc/proto/proto_serial.h"

/* Largest [type][fields][crc], its COBS encoding, and a whole frame with the terminator. */
#define SERIAL_FRAME_PAYLOAD_MAX (PROTO_SERIAL_MAX_SIZE + PROTO_SERIAL_TRAILER_SIZE)
#define SERIAL_FRAME_ENCODED_MAX COBS_ENCODED_MAX(SERIAL_FRAME_PAYLOAD_MAX)
#define SERIAL_FRAME_MAX (SERIAL_FRAME_ENCODED_MAX + 1u)

/* The frame CRC of an encoded serial message msg[0..len). */
uint16_t serial_frame_crc(const uint8_t *msg, size_t len, uint8_t crc_extra);

/* Frame msg[0..len), one encoded serial message (e.g. from proto_serial_status_encode()),
 * into out[0..cap). Returns the frame length including the 0x00 terminator, or
 * UWBLOC_ERR_ARG, UWBLOC_ERR_SHORT (no type byte, or shorter than its message),
 * UWBLOC_ERR_TYPE (unknown type), UWBLOC_ERR_LONG, UWBLOC_ERR_NOSPACE. */
int serial_frame_encode(const uint8_t *msg, size_t len, uint8_t *out, size_t cap);

/* Why frames were dropped; the host's FrameReader counts the same things the same way. */
struct serial_frame_stats {
	uint32_t frames;       /* good messages delivered */
	uint32_t garbage;      /* not valid COBS */
	uint32_t crc;          /* CRC mismatch */
	uint32_t truncated;    /* shorter than type + CRC, or than the type's message */
	uint32_t oversized;    /* longer than the largest frame, or than the type's message */
	uint32_t unknown_type; /* type byte names no serial message */
};

struct serial_frame_rx {
	uint8_t buf[SERIAL_FRAME_ENCODED_MAX]; /* the frame so far, still COBS encoded */
	size_t len;
	bool dropping; /* an oversized frame is being skipped up to its 0x00 */
	struct serial_frame_stats stats;
};

void serial_frame_rx_init(struct serial_frame_rx *rx);

/* Feed one received byte. Returns the length of a complete, CRC-checked message copied to
 * msg[0..cap) (type and fields, CRC removed); 0 when no frame ended (or an empty one did);
 * or a negative code for a frame that ended and was dropped and counted: UWBLOC_ERR_FRAMING,
 * UWBLOC_ERR_SHORT, UWBLOC_ERR_TYPE, UWBLOC_ERR_CRC, UWBLOC_ERR_LONG, UWBLOC_ERR_NOSPACE
 * (the message does not fit msg; counted as oversized), UWBLOC_ERR_ARG. */
int serial_frame_rx_push(struct serial_frame_rx *rx, uint8_t byte, uint8_t *msg, size_t cap);

#endif
