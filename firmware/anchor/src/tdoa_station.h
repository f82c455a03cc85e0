/* The TDoA transmitter role (build with ROLE=tdoa; docs/tdoa.md): the core's TDoA anchor
 * (uwbloc/tdoa_anchor.h) on this board's DW1000, broadcasting in its slot of the room's cycle
 * through the radio ops' delayed transmission. The cycle is the build's, the same for every
 * anchor of a room: UWBLOC_TDOA_SLOTS slots (make SLOTS, default 8) of UWBLOC_TDOA_SLOT_US
 * (make SLOT_US, default 1000). The slot is UWBLOC_TDOA_SLOT (make SLOT) or else the anchor id,
 * so anchors 0..SLOTS-1 need nothing but their DIP switches; an anchor whose slot does not fit
 * the cycle does not start (serial_status FAULT). */
#ifndef ANCHOR_TDOA_STATION_H
#define ANCHOR_TDOA_STATION_H

#include "uwbloc/dw1000.h"
#include "uwbloc/tdoa_anchor.h"

#ifndef UWBLOC_TDOA_SLOTS
#define UWBLOC_TDOA_SLOTS 8
#endif
#ifndef UWBLOC_TDOA_SLOT_US
/* 1 ms. Between the end of the predecessor's 91-byte packet (133 us after its RMARKER) and the
 * command of its own delayed transmission, which must come 155 us before that one's RMARKER,
 * the board reads one packet and loads the other over its polled 10.5 MHz SPI: 206 us of SPI
 * and interrupt latency measured on the host build (tests/firmware/test_anchor_tdoa_role.py),
 * CPU time not counted. A 0.5 ms slot would leave nothing for the CPU; 1 ms leaves 500 us. */
#define UWBLOC_TDOA_SLOT_US 1000
#endif
#if UWBLOC_TDOA_SLOTS < 1 || UWBLOC_TDOA_SLOTS > TDOA_MAX_SLOTS
#error "SLOTS must be 1..32"
#endif
#if UWBLOC_TDOA_SLOT_US < 1 || UWBLOC_TDOA_SLOTS * UWBLOC_TDOA_SLOT_US > TDOA_MAX_CYCLE_US
#error "SLOTS x SLOT_US must be a cycle of at most 15000 us"
#endif
#if defined(UWBLOC_TDOA_SLOT) && (UWBLOC_TDOA_SLOT < 0 || UWBLOC_TDOA_SLOT >= UWBLOC_TDOA_SLOTS)
#error "SLOT must be below SLOTS"
#endif

/* The settings of anchor `id` (0-255): its address (address_anchor_of), the network's PAN, its
 * slot and the build's cycle; the core's defaults for the rest. */
void tdoa_station_config(struct tdoa_anchor_config *cfg, uint8_t id);
/* The engine on the initialised radio; UWBLOC_ERR_RANGE when the slot does not fit the cycle.
 * The caller then sends RADIO_EVENT_INIT. */
int tdoa_station_init(struct tdoa_anchor *a, struct dw1000_dev *dw, uint8_t id);

#endif
