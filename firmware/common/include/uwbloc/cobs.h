/* Consistent Overhead Byte Stuffing (Cheshire & Baker 1999): turns any bytes into bytes without
 * 0x00, so 0x00 can end a frame on a byte stream. Output matches the PyPI `cobs` package byte
 * for byte, including its rule that data ending on a full 254-byte block gets no final block. */
#ifndef UWBLOC_COBS_H
#define UWBLOC_COBS_H

#include "uwbloc/port.h"

/* Worst-case encoded size of n input bytes (terminator not included). */
#define COBS_ENCODED_MAX(n) ((n) + (n) / 254u + 1u)

/* Longest input either function accepts, so every length fits the int return value. */
#define COBS_MAX_LEN ((size_t)0x3FFFFFFF)

/* Encode in[0..len) into out[0..cap). Returns the encoded length (no 0x00 in it, no
 * terminator), UWBLOC_ERR_NOSPACE (out may be partly written) or UWBLOC_ERR_ARG. */
int cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

/* Decode in[0..len) (without terminator) into out[0..cap); out may equal in. Returns the
 * decoded length, UWBLOC_ERR_FRAMING (a 0x00 inside, or a block running past the end),
 * UWBLOC_ERR_NOSPACE or UWBLOC_ERR_ARG. */
int cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

#endif
