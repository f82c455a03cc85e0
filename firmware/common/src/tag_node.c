/* The deck's two modes on one radio: the TWR tag or the TDoA listener (tag_node.h). */
#include "uwbloc/tag_node.h"

int tag_node_init(struct tag_node *n, const struct tag_config *twr, const struct tdoa_tag_config *tdoa,
		  struct radio radio)
{
	if (n == NULL || twr == NULL || tdoa == NULL)
		return UWBLOC_ERR_ARG;
	*n = (struct tag_node){.mode = PROTO_TAG_MODE_TWR, .tdoa_deadline = UWBLOC_NEVER};
	int err = tag_engine_init(&n->twr, twr, radio);
	return err < 0 ? err : tdoa_tag_init(&n->tdoa, tdoa, radio);
}

int tag_node_set_mode(struct tag_node *n, uint8_t mode)
{
	if (n == NULL)
		return UWBLOC_ERR_ARG;
	if (!proto_tag_mode_is_valid(mode))
		return UWBLOC_ERR_RANGE;
	if (mode == n->mode)
		return 0;
	if (n->mode == PROTO_TAG_MODE_TWR)
		tag_engine_suspend(&n->twr);
	n->mode = mode;
	n->count.mode_changes++;
	return 1;
}

uwbloc_time_us tag_node_on_event(struct tag_node *n, enum radio_event ev, uwbloc_time_us now)
{
	if (n == NULL)
		return UWBLOC_NEVER;
	if (n->mode == PROTO_TAG_MODE_TDOA && ev == RADIO_EVENT_PACKET_SENT)
		ev = RADIO_EVENT_INIT; /* a TWR frame that left before the switch: listen afresh */
	if (ev == RADIO_EVENT_INIT) {
		/* The receiver must be off before it is enabled again, whatever the other mode's
		 * engine left running (a PING on the air, a receiver waiting for an ANSWER). */
		struct radio r = n->twr.twr.radio;
		if (r.ops->trx_off(r.user) < 0)
			n->count.radio_errors++;
	}
	if (n->mode == PROTO_TAG_MODE_TWR)
		return tag_engine_on_event(&n->twr, ev, now);
	if (ev == RADIO_EVENT_TIMEOUT && now < n->tdoa_deadline)
		return n->tdoa_deadline;
	n->tdoa_deadline = tdoa_tag_on_event(&n->tdoa, ev, now);
	return n->tdoa_deadline;
}

int tag_node_handle(struct tag_node *n, const struct attitude_sample *att, const uint8_t *request, size_t len,
		    uint8_t *reply, size_t cap, uwbloc_time_us now, uwbloc_time_us *deadline)
{
	if (n == NULL || deadline == NULL)
		return UWBLOC_ERR_ARG;
	uint8_t before = n->mode;
	int out = app_server_handle_node(n, att, request, len, reply, cap, now);
	bool configured = out > 0 && len > 0u && request[0] == PROTO_APP_TYPE_CONFIG_SET &&
			  reply[0] == PROTO_APP_TYPE_CONFIG;
	if (configured && n->mode != before)
		*deadline = tag_node_on_event(n, RADIO_EVENT_INIT, now);
	else if (configured && n->mode == PROTO_TAG_MODE_TWR) /* new anchors or slots: re-plan now */
		*deadline = tag_node_on_event(n, RADIO_EVENT_TIMEOUT, now);
	return out;
}
