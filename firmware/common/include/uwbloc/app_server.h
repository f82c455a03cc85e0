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

/* Handle request[0..len); writes the reply into reply[0..cap). Returns the reply length (an
 * app_error reply for a refused request) or a negative error when no reply fits. */
int app_server_handle(struct tag_engine *tag, const struct attitude_sample *att,
		      const uint8_t *request, size_t len, uint8_t *reply, size_t cap,
		      uwbloc_time_us now);

#endif
