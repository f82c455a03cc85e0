/* The 802.15.4 short-address plan (protocol/uwbloc.yaml, docs/radio.md): anchors, tags and the
 * base station live in disjoint blocks, so an anchor id 0-255 can never name a tag, the base
 * station or broadcast. */
#ifndef UWBLOC_ADDRESS_H
#define UWBLOC_ADDRESS_H

#include "uwbloc/proto/proto_common.h"

/* Anchor `id` (0-255, as the Crazyflie numbers its anchors). */
static inline uint16_t address_anchor_of(uint8_t id)
{
	return (uint16_t)(PROTO_ADDR_ANCHOR_BASE + id);
}

/* Tag `slot` (0-255, the last byte of its Crazyradio address). */
static inline uint16_t address_tag_of(uint8_t slot)
{
	return (uint16_t)(PROTO_ADDR_TAG_BASE + slot);
}

/* True when `address` is an anchor's; its id goes to *id (may be NULL). */
static inline bool address_anchor_id(uint16_t address, uint8_t *id)
{
	if (address < PROTO_ADDR_ANCHOR_BASE || address > PROTO_ADDR_ANCHOR_BASE + 0xFF)
		return false;
	if (id != NULL)
		*id = (uint8_t)(address - PROTO_ADDR_ANCHOR_BASE);
	return true;
}

#endif
