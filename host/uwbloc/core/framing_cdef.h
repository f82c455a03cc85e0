/* cffi declarations of the serial framing, COBS and CRC-16 (firmware/common/include/uwbloc/
 * cobs.h, crc16.h, serial_frame.h), so tests check them against the Python implementations. */
#define COBS_MAX_LEN ...
int cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);
int cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

#define CRC16_KERMIT_INIT ...
#define CRC16_CCITT_FALSE_INIT ...
uint16_t crc16_kermit_update(uint16_t crc, const uint8_t *data, size_t len);
uint16_t crc16_ccitt_false_update(uint16_t crc, const uint8_t *data, size_t len);
uint16_t crc16_kermit(const uint8_t *data, size_t len);
uint16_t crc16_ccitt_false(const uint8_t *data, size_t len);

#define SERIAL_FRAME_PAYLOAD_MAX ...
#define SERIAL_FRAME_ENCODED_MAX ...
#define SERIAL_FRAME_MAX ...
uint16_t serial_frame_crc(const uint8_t *msg, size_t len, uint8_t crc_extra);
int serial_frame_encode(const uint8_t *msg, size_t len, uint8_t *out, size_t cap);
struct serial_frame_stats {
	uint32_t frames; uint32_t garbage; uint32_t crc; uint32_t truncated; uint32_t oversized;
	uint32_t unknown_type;
};
struct serial_frame_rx { size_t len; bool dropping; struct serial_frame_stats stats; ...; };
void serial_frame_rx_init(struct serial_frame_rx *rx);
int serial_frame_rx_push(struct serial_frame_rx *rx, uint8_t byte, uint8_t *msg, size_t cap);
