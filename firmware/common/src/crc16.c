#include "uwbloc/crc16.h"

uint16_t crc16_kermit_update(uint16_t crc, const uint8_t *data, size_t len)
{
	if (data == NULL)
		return crc;
	for (size_t i = 0; i < len; i++) {
		crc = (uint16_t)(crc ^ data[i]);
		for (int b = 0; b < 8; b++)
			crc = (crc & 1u) ? (uint16_t)((crc >> 1) ^ 0x8408u) : (uint16_t)(crc >> 1);
	}
	return crc;
}

uint16_t crc16_ccitt_false_update(uint16_t crc, const uint8_t *data, size_t len)
{
	if (data == NULL)
		return crc;
	for (size_t i = 0; i < len; i++) {
		crc = (uint16_t)(crc ^ (uint16_t)((uint16_t)data[i] << 8));
		for (int b = 0; b < 8; b++)
			crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
	}
	return crc;
}

uint16_t crc16_kermit(const uint8_t *data, size_t len)
{
	return crc16_kermit_update(CRC16_KERMIT_INIT, data, len);
}

uint16_t crc16_ccitt_false(const uint8_t *data, size_t len)
{
	return crc16_ccitt_false_update(CRC16_CCITT_FALSE_INIT, data, len);
}
