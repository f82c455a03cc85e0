#include "tdoa_station.h"

#include "uwbloc/address.h"

void tdoa_station_config(struct tdoa_anchor_config *cfg, uint8_t id)
{
#ifdef UWBLOC_TDOA_SLOT
	uint8_t slot = UWBLOC_TDOA_SLOT;
#else
	uint8_t slot = id; /* tdoa_anchor_init refuses it when it is not below the slot count */
#endif
	*cfg = (struct tdoa_anchor_config){
		.pan_id = PROTO_PAN_ID,
		.address = address_anchor_of(id),
		.anchor_id = id,
		.slot = slot,
		.slot_count = UWBLOC_TDOA_SLOTS,
		.slot_us = UWBLOC_TDOA_SLOT_US,
	};
}

int tdoa_station_init(struct tdoa_anchor *a, struct dw1000_dev *dw, uint8_t id)
{
	struct tdoa_anchor_config cfg;
	tdoa_station_config(&cfg, id);
	return tdoa_anchor_init(a, &cfg, dw1000_radio(dw));
}
