/* The Crazyflie's side of the air in the mode the host selects (app_config_set.mode): the TWR
 * tag (tag_engine.h, distances pages) or the TDoA listener (tdoa_tag.h, TDoA pages), on one
 * radio. Only the engine of the mode in force gets the radio's events; the other keeps its
 * settings (a TWR deck switched to TDoA and back ranges the same anchors in the same slot).
 *
 *     tag_node_init(&node, &twr_cfg, &tdoa_cfg, radio);           (TWR, as a deck boots)
 *     deadline = tag_node_on_event(&node, RADIO_EVENT_INIT, now);
 *     ...each radio event and each passed deadline: deadline = tag_node_on_event(...)
 *     ...each app-channel request: len = tag_node_handle(&node, &att, req, n, reply, cap, now, &deadline)
 */
#ifndef UWBLOC_TAG_NODE_H
#define UWBLOC_TAG_NODE_H

#include "uwbloc/app_server.h"
#include "uwbloc/tdoa_tag.h"

struct tag_node_counters {
	uint32_t mode_changes;
	uint32_t radio_errors; /* the transceiver refused to stop at a mode change */
};

struct tag_node {
	uint8_t mode; /* PROTO_TAG_MODE_* */
	struct tag_engine twr;
	struct tdoa_tag tdoa;
	uwbloc_time_us tdoa_deadline; /* the listener's (a receiver to retry), UWBLOC_NEVER if none */
	struct tag_node_counters count;
};

/* Both engines on the one radio; the node starts in TWR mode. */
int tag_node_init(struct tag_node *n, const struct tag_config *twr, const struct tdoa_tag_config *tdoa,
		  struct radio radio);
/* The engine of the mode in force handles the event. RADIO_EVENT_INIT stops the transceiver
 * first (whatever the other engine left running) and starts that engine afresh. A TIMEOUT
 * before the listener's deadline is ignored (its receiver is on and must not be re-enabled). */
uwbloc_time_us tag_node_on_event(struct tag_node *n, enum radio_event ev, uwbloc_time_us now);
/* Switch to `mode` (PROTO_TAG_MODE_*): 1 when it changed (the caller then sends
 * RADIO_EVENT_INIT), 0 when it was in force already, UWBLOC_ERR_RANGE for an unknown mode.
 * Leaving TWR drops the exchange under way (nothing enters the distance table). */
int tag_node_set_mode(struct tag_node *n, uint8_t mode);
/* Answer one app-channel request (app_server_handle_node) and let the engine re-plan when the
 * request changed what it does (a config_set): *deadline, the platform's next call, is updated
 * then. Returns the reply's length or a negative error when none fits. */
int tag_node_handle(struct tag_node *n, const struct attitude_sample *att, const uint8_t *request, size_t len,
		    uint8_t *reply, size_t cap, uwbloc_time_us now, uwbloc_time_us *deadline);

#endif
