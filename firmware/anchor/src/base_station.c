#include "base_station.h"

#include "uwbloc/proto/proto_common.h"

/* The bridge's messages go out framed (COBS + CRC) on the host link. */
static int base_station_sink(void *user, const uint8_t *msg, size_t len)
{
	return host_link_send((struct host_link *)user, msg, len);
}

int base_station_init(struct base_station *b, struct dw1000_dev *dw, struct host_link *link, uwbloc_time_us now)
{
	*b = (struct base_station){.link = link};
	struct base_bridge_config cfg;
	base_bridge_config_default(&cfg);
	int err = base_bridge_init(&b->bridge, &cfg, dw1000_radio(dw),
				   (struct base_sink){.send = base_station_sink, .user = link});
	if (err < 0)
		return err;
	(void)base_bridge_on_event(&b->bridge, RADIO_EVENT_INIT, now);
	return UWBLOC_OK;
}
