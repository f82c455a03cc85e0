/* The Crazyflie's side of the app channel: turns one host request into one reply from the
 * tag engine's state (seed 4.1.1: distances and attitude are polled every 15 ms). */
#ifndef UWBLOC_APP_SERVER_H
#define UWBLOC_APP_SERVER_H

#include "uwbloc/tag_engine.h"

/* The onboard attitude estimate, supplied by the platform (stabilizer.roll/pitch/yaw). */
struct attitude_sample {
	uint16_t seq;
	uint32_t t_ms;
	float roll_deg, pitch_deg, yaw_deg;
};

struct tag_node;

/* Handle request[0..len) for a tag that only ranges (TWR mode; a config_set asking for another
 * mode is refused with UWBLOC_ERR_RANGE); writes the reply into reply[0..cap). Returns the reply
 * length (an app_error reply for a refused request) or a negative error when no reply fits. */
int app_server_handle(struct tag_engine *tag, const struct attitude_sample *att,
		      const uint8_t *request, size_t len, uint8_t *reply, size_t cap,
		      uwbloc_time_us now);
/* The same for a deck with both modes (tag_node.h): a config_set also selects the mode; the
 * TDoA table's pages (poll TDOA, tdoa_app_page) are served while it listens, the distances
 * while it ranges (the other is refused with UWBLOC_ERR_STATE). The platform calls
 * tag_node_handle, which also lets the engine re-plan. */
int app_server_handle_node(struct tag_node *node, const struct attitude_sample *att,
			   const uint8_t *request, size_t len, uint8_t *reply, size_t cap,
			   uwbloc_time_us now);

#endif
