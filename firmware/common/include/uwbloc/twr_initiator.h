/* One DS-TWR exchange from the initiator's side: PING -> ANSWER -> FINAL -> REPORT. Used by the
 * tag engine (Crazyflie) and by anchors during self-localization. */
#ifndef UWBLOC_TWR_INITIATOR_H
#define UWBLOC_TWR_INITIATOR_H

#include "uwbloc/tdma.h"

enum twr_initiator_state {
	TWR_INIT_IDLE = 0,
	TWR_INIT_PING_SENDING,
	TWR_INIT_WAIT_ANSWER,
	TWR_INIT_FINAL_SENDING,
	TWR_INIT_WAIT_REPORT,
	TWR_INIT_DONE,
};

struct twr_initiator_config {
	uint16_t pan_id;
	uint16_t address;
	uint32_t reply_timeout_us;  /* how long to wait for ANSWER, and again for REPORT */
	int32_t antenna_delay_ticks; /* see twr_distance_mm() */
};

struct twr_initiator {
	struct twr_initiator_config cfg;
	struct radio radio;
	enum twr_initiator_state state;
	uint16_t target;
	uint8_t seq;
	uwb_ts t1, t4, t5;
	uwbloc_time_us deadline;
	/* The slot fields of the next PING (all zero: no slots); set by the caller before start. */
	struct tdma_claim claim;
	uwbloc_time_us started_us; /* when the PING was handed to the radio */
	bool answered;             /* an ANSWER came; its slot fields are in `answer` */
	struct tdma_claim answer;
	int32_t distance_mm; /* result once DONE: > 0, or 0 for a failed ranging */
	int result;          /* 0, or why it failed (UWBLOC_ERR_TIMEOUT, ...) */
};

int twr_initiator_init(struct twr_initiator *in, const struct twr_initiator_config *cfg,
		       struct radio radio);
/* Send a PING to `target`; returns the deadline to call back at. */
uwbloc_time_us twr_initiator_start(struct twr_initiator *in, uint16_t target, uwbloc_time_us now);
/* Handle a radio event or timeout; returns the next deadline, UWBLOC_NEVER once DONE. */
uwbloc_time_us twr_initiator_on_event(struct twr_initiator *in, enum radio_event ev, uwbloc_time_us now);
/* Give the exchange under way up now (radio off, result UWBLOC_ERR_TIMEOUT); no-op when idle or DONE. */
void twr_initiator_abort(struct twr_initiator *in);

#endif
