/* The two CRC-16s of uwbloc, both polynomial 0x1021 without final xor:
 * KERMIT (reflected, init 0): the 802.15.4 FCS the DW1000 appends and checks;
 * CCITT-FALSE (not reflected, init 0xFFFF): the serial frames' checksum.
 * Bitwise, table-free: the frames are tens of bytes, flash is not free. */
#ifndef UWBLOC_CRC16_H
#define UWBLOC_CRC16_H

#include "uwbloc/port.h"

#define CRC16_KERMIT_INIT 0x0000u
#define CRC16_CCITT_FALSE_INIT 0xFFFFu

/* Continue a CRC over data[0..len); start from the _INIT value. */
uint16_t crc16_kermit_update(uint16_t crc, const uint8_t *data, size_t len);
uint16_t crc16_ccitt_false_update(uint16_t crc, const uint8_t *data, size_t len);

/* The CRC of data[0..len) in one call. */
uint16_t crc16_kermit(const uint8_t *data, size_t len);
uint16_t crc16_ccitt_false(const uint8_t *data, size_t len);

#endif
