/* COBS encoder and decoder: bounded by the caller's buffers, no state. */
#include "uwbloc/cobs.h"

#include "uwbloc/proto/proto_common.h"

int cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
	size_t o = 1;       /* next output byte */
	size_t code_at = 0; /* where the open block's code byte goes */
	uint8_t code = 1;   /* open block's length + 1 */

	if (in == NULL || out == NULL || len > COBS_MAX_LEN)
		return UWBLOC_ERR_ARG;
	if (cap < 1)
		return UWBLOC_ERR_NOSPACE;
	for (size_t i = 0; i < len; i++) {
		if (in[i] != 0) {
			if (o >= cap)
				return UWBLOC_ERR_NOSPACE;
			out[o++] = in[i];
			code++;
			if (code != 0xFF)
				continue;
			/* A full block implies no zero; when it ends the data, no final block follows. */
			if (i + 1 == len) {
				out[code_at] = code;
				return (int)o;
			}
		}
		/* Close the block at a zero byte or when it is full. */
		out[code_at] = code;
		if (o >= cap)
			return UWBLOC_ERR_NOSPACE;
		code_at = o++;
		code = 1;
	}
	out[code_at] = code;
	return (int)o;
}

int cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
	size_t i = 0, o = 0;

	if (in == NULL || out == NULL || len > COBS_MAX_LEN)
		return UWBLOC_ERR_ARG;
	/* o <= i throughout, so decoding in place only overwrites bytes already read. */
	while (i < len) {
		uint8_t code = in[i++];
		if (code == 0)
			return UWBLOC_ERR_FRAMING;
		size_t end = i + (size_t)code - 1u;
		if (end > len)
			return UWBLOC_ERR_FRAMING;
		while (i < end) {
			uint8_t b = in[i++];
			if (b == 0)
				return UWBLOC_ERR_FRAMING;
			if (o >= cap)
				return UWBLOC_ERR_NOSPACE;
			out[o++] = b;
		}
		/* Every block but the last implies a zero, except a full (0xFF) one. */
		if (i < len && code != 0xFF) {
			if (o >= cap)
				return UWBLOC_ERR_NOSPACE;
			out[o++] = 0;
		}
	}
	return (int)o;
}
