/* TDoA anchor: slots taken from the latest packet heard, delayed TX carrying its own time,
 * anchor-to-anchor DS-TWR from the broadcast packets. */
#include "uwbloc/tdoa_anchor.h"

#include "uwbloc/proto/proto_common.h"
#include "uwbloc/tdoa_clock.h"
#include "uwbloc/twr.h"

/* Remote receive times are sent only while their 32-bit form is unambiguous to a listener
 * that knows the packet's full transmit time (the same rule as Bitcraze's TDoA3). */
#define TDOA_ANCHOR_MAX_REMOTE_AGE ((uint64_t)1 << 31)
#define TDOA_ANCHOR_BUCKET_MAX 4u

static uint32_t tdoa_anchor_random(struct tdoa_anchor *a)
{
	/* xorshift32: start-up waits and the slot shifts of a lonely anchor need no better */
	uint32_t x = a->rng;
	x ^= x << 13;
	x ^= x >> 17;
	x ^= x << 5;
	a->rng = x;
	return x;
}

int tdoa_anchor_init(struct tdoa_anchor *a, const struct tdoa_anchor_config *cfg, struct radio radio)
{
	if (a == NULL || cfg == NULL || radio.ops == NULL || radio.ops->tx_start_at == NULL)
		return UWBLOC_ERR_ARG;
	if (cfg->slot_count == 0u || cfg->slot_count > TDOA_MAX_SLOTS || cfg->slot >= cfg->slot_count ||
	    cfg->slot_us == 0u || (uint32_t)cfg->slot_count * cfg->slot_us > TDOA_MAX_CYCLE_US)
		return UWBLOC_ERR_RANGE;
	*a = (struct tdoa_anchor){0};
	a->cfg = *cfg;
	if (a->cfg.distance_gate_mm == 0u)
		a->cfg.distance_gate_mm = TDOA_ANCHOR_DEFAULT_GATE_MM;
	if (a->cfg.margin_us == 0u)
		a->cfg.margin_us = TDOA_ANCHOR_DEFAULT_MARGIN_US;
	a->radio = radio;
	/* slot_us * TICK_HZ / 10^6, rounded: every anchor computes the same number */
	a->slot_ticks = ((uint64_t)cfg->slot_us * (PROTO_TICK_HZ / 100000u) + 5u) / 10u;
	a->cycle_us = (uint32_t)cfg->slot_count * cfg->slot_us;
	a->rng = ((uint32_t)cfg->anchor_id + 1u) * 2654435761u ^ cfg->address ^ 0x5bd1e995u;
	if (a->rng == 0u)
		a->rng = 1u;
	a->deadline = UWBLOC_NEVER;
	return UWBLOC_OK;
}

uint16_t tdoa_anchor_distance_mm(const struct tdoa_anchor *a, uint8_t id)
{
	if (a == NULL)
		return 0;
	for (size_t i = 0; i < TDOA_ANCHOR_MAX_REMOTES; i++) {
		const struct tdoa_anchor_remote *r = &a->remote[i];
		if (r->used && r->id == id && r->dist_samples > 0u) {
			int32_t mm = (r->dist_q8 + 128) / 256;
			return (uint16_t)(mm < 1 ? 1 : mm > UINT16_MAX ? UINT16_MAX : mm);
		}
	}
	return 0;
}

static uwbloc_time_us tdoa_anchor_listen(struct tdoa_anchor *a)
{
	if (a->state == TDOA_ANCHOR_SENDING)
		a->state = TDOA_ANCHOR_LISTENING;
	/* A refused receiver is not fatal: the next deadline sends, and listening resumes after it. */
	if (a->radio.ops->rx_start(a->radio.user) < 0)
		a->count.radio_errors++;
	return a->deadline;
}

/* The remote's slot, or a free one, or the one heard least recently. */
static struct tdoa_anchor_remote *tdoa_anchor_remote_get(struct tdoa_anchor *a, uint8_t id)
{
	struct tdoa_anchor_remote *free_slot = NULL, *oldest = NULL;
	for (size_t i = 0; i < TDOA_ANCHOR_MAX_REMOTES; i++) {
		struct tdoa_anchor_remote *r = &a->remote[i];
		if (!r->used) {
			if (free_slot == NULL)
				free_slot = r;
		} else if (r->id == id) {
			return r;
		} else if (oldest == NULL || r->heard_us < oldest->heard_us) {
			oldest = r;
		}
	}
	struct tdoa_anchor_remote *r = free_slot != NULL ? free_slot : oldest;
	*r = (struct tdoa_anchor_remote){.used = true, .id = id};
	return r;
}

/* --- the packet */

static size_t tdoa_anchor_pick_remotes(const struct tdoa_anchor *a, uwb_ts at, struct proto_uwb_tdoa *pkt)
{
	/* the most recently heard first: a listening tag pairs a packet with its predecessor */
	bool taken[TDOA_ANCHOR_MAX_REMOTES] = {false};
	size_t n = 0;
	while (n < PROTO_TDOA_REMOTES) {
		const struct tdoa_anchor_remote *best = NULL;
		size_t best_i = 0;
		uint64_t best_age = TDOA_ANCHOR_MAX_REMOTE_AGE;
		for (size_t i = 0; i < TDOA_ANCHOR_MAX_REMOTES; i++) {
			const struct tdoa_anchor_remote *r = &a->remote[i];
			if (!r->used || taken[i])
				continue;
			uint64_t age = twr_interval(at, r->rx_ts);
			if (age < best_age) {
				best_age = age;
				best = r;
				best_i = i;
			}
		}
		if (best == NULL)
			break;
		taken[best_i] = true;
		struct proto_tdoa_remote *e = &pkt->remotes[n++];
		e->anchor = best->id;
		e->seq = best->seq;
		e->rx_time = (uint32_t)(best->rx_ts & 0xFFFFFFFFu);
		e->distance_mm = tdoa_anchor_distance_mm(a, best->id);
	}
	return n;
}

static int tdoa_anchor_build(struct tdoa_anchor *a, bool delayed, uwb_ts at, uwbloc_time_us now,
			     uint8_t *frame, size_t cap)
{
	struct proto_uwb_tdoa pkt = {
		.hdr = {.seq = (uint8_t)(a->seq + 1u), .pan_id = a->cfg.pan_id, .dst = PROTO_ADDR_BROADCAST,
			.src = a->cfg.address},
		.anchor = a->cfg.anchor_id,
		.slot = a->cfg.slot,
		.slot_count = a->cfg.slot_count,
		.slot_us = a->cfg.slot_us,
	};
	if (delayed && a->tx_delay_known) {
		pkt.flags |= PROTO_TDOA_FLAG_TX_TIME;
		pkt.tx_time = (at + a->tx_delay) & UWB_TS_MASK;
	}
	if (a->heard_us != 0u && now - a->heard_us <= a->cycle_us)
		pkt.flags |= PROTO_TDOA_FLAG_SYNCED;
	if (delayed)
		pkt.remote_count = (uint8_t)tdoa_anchor_pick_remotes(a, at, &pkt);
	return proto_uwb_tdoa_encode(&pkt, frame, cap);
}

/* Load the packet for radio time `at` (the slot's start); on a missed slot wait for the next. */
static uwbloc_time_us tdoa_anchor_load(struct tdoa_anchor *a, uwb_ts at, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_TDOA_SIZE];
	at = at & UWB_TS_MASK & ~(RADIO_TX_AT_GRID - 1u);
	int len = tdoa_anchor_build(a, true, at, now, frame, sizeof frame);
	int err = len < 0 ? len : a->radio.ops->tx_start_at(a->radio.user, frame, (size_t)len, 0u, at);
	if (err < 0) {
		if (err == UWBLOC_ERR_TIMEOUT)
			a->count.late++;
		else
			a->count.tx_errors++;
		a->plan_at = (at + (uint64_t)a->cfg.slot_count * a->slot_ticks) & UWB_TS_MASK;
		a->deadline = now + a->cycle_us;
		return tdoa_anchor_listen(a);
	}
	a->seq++;
	a->state = TDOA_ANCHOR_SENDING;
	a->sending_delayed = true;
	a->sending_at = at;
	a->plan_valid = false;
	a->deadline = now + a->cycle_us; /* watchdog: the packet leaves within two slots */
	return a->deadline;
}

/* Nobody heard yet: send at once, so that the others (and this anchor's schedule) have a time. */
static uwbloc_time_us tdoa_anchor_send_now(struct tdoa_anchor *a, uwbloc_time_us now)
{
	uint8_t frame[PROTO_UWB_TDOA_SIZE];
	int len = tdoa_anchor_build(a, false, 0u, now, frame, sizeof frame);
	if (len < 0 || a->radio.ops->tx_start(a->radio.user, frame, (size_t)len, 0u) < 0) {
		a->count.tx_errors++;
		a->deadline = now + a->cycle_us;
		return tdoa_anchor_listen(a);
	}
	a->seq++;
	a->state = TDOA_ANCHOR_SENDING;
	a->sending_delayed = false;
	a->deadline = now + a->cycle_us;
	return a->deadline;
}

static uwbloc_time_us tdoa_anchor_on_sent(struct tdoa_anchor *a, uwbloc_time_us now)
{
	if (a->state != TDOA_ANCHOR_SENDING)
		return a->deadline;
	uwb_ts ts = 0;
	if (a->radio.ops->tx_timestamp(a->radio.user, &ts) < 0) {
		a->count.radio_errors++;
		return tdoa_anchor_listen(a);
	}
	ts &= UWB_TS_MASK;
	uwb_ts base = ts;
	if (a->sending_delayed) {
		uwb_ts delay = twr_interval(ts, a->sending_at);
		if (a->tx_delay_known && delay != a->tx_delay)
			a->count.stamp_changes++;
		a->tx_delay = delay;
		a->tx_delay_known = true;
		base = a->sending_at;
	}
	a->last_tx = ts;
	a->sent_any = true;
	a->count.sent++;
	/* Our own cycle, until another anchor's packet says where our slot is. Alone (nothing
	 * heard this cycle) the next packet moves by a random number of slots. */
	uint32_t shift = 0;
	if (a->heard_us == 0u || now - a->heard_us > a->cycle_us)
		shift = tdoa_anchor_random(a) % a->cfg.slot_count;
	a->plan_at = (base + ((uint64_t)a->cfg.slot_count + shift) * a->slot_ticks) & UWB_TS_MASK;
	a->plan_valid = true;
	a->deadline = now + a->cycle_us + shift * a->cfg.slot_us - a->cfg.slot_us + a->cfg.margin_us;
	a->state = TDOA_ANCHOR_LISTENING;
	return tdoa_anchor_listen(a);
}

/* --- what the other anchors say */

static void tdoa_anchor_distance_sample(struct tdoa_anchor *a, struct tdoa_anchor_remote *r,
					const struct proto_uwb_tdoa *pkt, uwb_ts rx_ts)
{
	/* DS-TWR started by the remote: its previous packet (T1, our T2), our latest (T3, its
	 * T4), its current one (T5, our T6). */
	if (!a->sent_any || !r->tx_valid || !(pkt->flags & PROTO_TDOA_FLAG_TX_TIME) ||
	    r->seq != (uint8_t)(pkt->hdr.seq - 1u))
		return;
	const struct proto_tdoa_remote *mine = NULL;
	for (size_t i = 0; i < pkt->remote_count; i++) {
		if (pkt->remotes[i].anchor == a->cfg.anchor_id) {
			mine = &pkt->remotes[i];
			break;
		}
	}
	if (mine == NULL || mine->seq != a->seq)
		return;
	/* our packet must lie between its two */
	if (twr_interval(a->last_tx, r->rx_ts) >= twr_interval(rx_ts, r->rx_ts))
		return;
	struct twr_intervals iv = {
		.round1 = tdoa_interval32(mine->rx_time, (uint32_t)(r->tx_ts & 0xFFFFFFFFu)),
		.reply1 = twr_interval(a->last_tx, r->rx_ts),
		.round2 = twr_interval(rx_ts, a->last_tx),
		.reply2 = tdoa_interval32((uint32_t)(pkt->tx_time & 0xFFFFFFFFu), mine->rx_time),
	};
	int32_t mm = 0;
	if (twr_distance_mm(&iv, 0, &mm) != UWBLOC_OK || mm <= 0 || mm >= UINT16_MAX)
		return;
	a->count.distance_samples++;
	int32_t x = mm * 256;
	if (r->dist_samples == 0u) {
		r->dist_q8 = x;
		r->dist_samples = 1;
		r->dist_bucket = 0;
		return;
	}
	int32_t diff = x - r->dist_q8;
	if (diff <= (int32_t)a->cfg.distance_gate_mm * 256 && diff >= -(int32_t)a->cfg.distance_gate_mm * 256) {
		int32_t n = r->dist_samples + 1u < TDOA_ANCHOR_DISTANCE_AVERAGE ? (int32_t)r->dist_samples + 1
									   : (int32_t)TDOA_ANCHOR_DISTANCE_AVERAGE;
		r->dist_q8 += diff / n;
		if (r->dist_samples < UINT16_MAX)
			r->dist_samples++;
		if (r->dist_bucket < TDOA_ANCHOR_BUCKET_MAX)
			r->dist_bucket++;
		return;
	}
	a->count.distance_outliers++;
	if (r->dist_bucket > 0u) {
		r->dist_bucket--;
		return;
	}
	r->dist_q8 = x; /* persistently different: the anchor was moved */
	r->dist_samples = 1;
}

static uwbloc_time_us tdoa_anchor_on_frame(struct tdoa_anchor *a, uwbloc_time_us now)
{
	if (a->state == TDOA_ANCHOR_SENDING) { /* cannot happen on a half-duplex radio */
		a->count.ignored++;
		return a->deadline;
	}
	uint8_t frame[PROTO_UWB_MAX_SIZE];
	int len = a->radio.ops->rx_read(a->radio.user, frame, sizeof frame);
	struct proto_uwb_tdoa pkt;
	if (len < 0 || proto_uwb_tdoa_decode(&pkt, frame, (size_t)len) != UWBLOC_OK ||
	    pkt.hdr.pan_id != a->cfg.pan_id) {
		a->count.ignored++;
		return tdoa_anchor_listen(a);
	}
	if (pkt.anchor == a->cfg.anchor_id) {
		a->count.id_conflicts++;
		return tdoa_anchor_listen(a);
	}
	uwb_ts rx_ts = 0;
	if (a->radio.ops->rx_timestamp(a->radio.user, &rx_ts) < 0) {
		a->count.radio_errors++;
		return tdoa_anchor_listen(a);
	}
	rx_ts &= UWB_TS_MASK;
	a->count.heard++;
	struct tdoa_anchor_remote *r = tdoa_anchor_remote_get(a, pkt.anchor);
	tdoa_anchor_distance_sample(a, r, &pkt, rx_ts);
	r->seq = pkt.hdr.seq;
	r->slot = pkt.slot;
	r->rx_ts = rx_ts;
	r->tx_valid = (pkt.flags & PROTO_TDOA_FLAG_TX_TIME) != 0u;
	r->tx_ts = pkt.tx_time;
	r->heard_us = now;
	if (pkt.slot_count != a->cfg.slot_count || pkt.slot_us != a->cfg.slot_us || pkt.slot == a->cfg.slot ||
	    pkt.slot >= a->cfg.slot_count) {
		a->count.slot_conflicts++;
		return tdoa_anchor_listen(a);
	}
	a->heard_us = now;
	/* Our slot is k slots after theirs; their slot started one time of flight before we
	 * heard it. */
	uint32_t k = ((uint32_t)a->cfg.slot + a->cfg.slot_count - pkt.slot) % a->cfg.slot_count;
	uint16_t mm = tdoa_anchor_distance_mm(a, pkt.anchor);
	uint64_t tof = (uint64_t)(tdoa_mm_to_ticks_q(mm) >> TDOA_Q);
	a->plan_at = (rx_ts - tof + k * a->slot_ticks) & UWB_TS_MASK;
	a->plan_valid = true;
	if (k == 1u)
		return tdoa_anchor_load(a, a->plan_at, now);
	a->deadline = now + (k - 1u) * a->cfg.slot_us + a->cfg.margin_us;
	return tdoa_anchor_listen(a);
}

static uwbloc_time_us tdoa_anchor_on_deadline(struct tdoa_anchor *a, uwbloc_time_us now)
{
	if (a->state == TDOA_ANCHOR_SENDING) { /* the packet never left */
		a->count.tx_errors++;
		a->state = TDOA_ANCHOR_LISTENING;
		a->plan_valid = false;
	}
	if (a->plan_valid)
		return tdoa_anchor_load(a, a->plan_at, now);
	return tdoa_anchor_send_now(a, now);
}

uwbloc_time_us tdoa_anchor_on_event(struct tdoa_anchor *a, enum radio_event ev, uwbloc_time_us now)
{
	if (a == NULL)
		return UWBLOC_NEVER;
	switch (ev) {
	case RADIO_EVENT_INIT:
		a->state = TDOA_ANCHOR_STARTING;
		a->plan_valid = false;
		/* listen a cycle and a random part of one first: anchors powered on together start
		 * at different times and the later ones join the first one's cycle */
		a->deadline = now + a->cycle_us + tdoa_anchor_random(a) % a->cycle_us;
		return tdoa_anchor_listen(a);
	case RADIO_EVENT_PACKET_RECEIVED:
		return tdoa_anchor_on_frame(a, now);
	case RADIO_EVENT_PACKET_SENT:
		return tdoa_anchor_on_sent(a, now);
	case RADIO_EVENT_TIMEOUT:
		if (now < a->deadline)
			return a->deadline;
		return tdoa_anchor_on_deadline(a, now);
	case RADIO_EVENT_RX_TIMEOUT:
	case RADIO_EVENT_RX_FAILED:
	default:
		if (a->state != TDOA_ANCHOR_SENDING)
			return tdoa_anchor_listen(a);
		return a->deadline;
	}
}
