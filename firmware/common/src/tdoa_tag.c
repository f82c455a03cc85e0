/* TDoA from the anchors' broadcast packets: per-anchor clock ratios, youngest-reference pairing,
 * exact fixed-point time differences, checks against what physics allows. */
#include "uwbloc/tdoa_tag.h"

#include "uwbloc/twr.h"

#define TDOA_TAG_MAX_SPAN ((uint64_t)1 << 31) /* tag-clock span of one TDoA; also 32-bit safety */

int tdoa_tag_init(struct tdoa_tag *t, const struct tdoa_tag_config *cfg, struct radio radio)
{
	if (t == NULL || cfg == NULL || radio.ops == NULL)
		return UWBLOC_ERR_ARG;
	*t = (struct tdoa_tag){0};
	t->cfg = *cfg;
	if (t->cfg.clock_gate_ticks == 0u)
		t->cfg.clock_gate_ticks = TDOA_TAG_DEFAULT_GATE_TICKS;
	if (t->cfg.max_excess_mm == 0u)
		t->cfg.max_excess_mm = TDOA_TAG_DEFAULT_EXCESS_MM;
	t->radio = radio;
	tdoa_table_init(&t->table);
	return UWBLOC_OK;
}

static struct tdoa_tag_anchor *tdoa_tag_find(struct tdoa_tag *t, uint8_t id)
{
	for (size_t i = 0; i < TDOA_TAG_MAX_ANCHORS; i++)
		if (t->anchor[i].used && t->anchor[i].id == id)
			return &t->anchor[i];
	return NULL;
}

/* A slot for a new anchor: a free one or the one heard least recently (a tag moving through
 * a large network meets new anchors and leaves old ones behind). */
static struct tdoa_tag_anchor *tdoa_tag_slot(struct tdoa_tag *t)
{
	struct tdoa_tag_anchor *oldest = &t->anchor[0];
	for (size_t i = 0; i < TDOA_TAG_MAX_ANCHORS; i++) {
		struct tdoa_tag_anchor *a = &t->anchor[i];
		if (!a->used)
			return a;
		if (a->heard_us < oldest->heard_us)
			oldest = a;
	}
	return oldest;
}

static uint16_t tdoa_tag_reported_distance(const struct tdoa_tag_anchor *from, uint8_t to)
{
	for (size_t i = 0; i < from->dist_count; i++)
		if (from->dist_id[i] == to)
			return from->dist_mm[i];
	return 0;
}

static void tdoa_tag_store(struct tdoa_tag_anchor *a, const struct proto_uwb_tdoa *pkt, uwb_ts rx_ts,
			   uwbloc_time_us now)
{
	a->seq = pkt->hdr.seq;
	a->rx_ts = rx_ts;
	a->tx_valid = (pkt->flags & PROTO_TDOA_FLAG_TX_TIME) != 0u;
	a->tx_ts = pkt->tx_time;
	a->heard_us = now;
}

static void tdoa_tag_store_distances(struct tdoa_tag_anchor *a, const struct proto_uwb_tdoa *pkt)
{
	a->dist_count = 0;
	for (size_t i = 0; i < pkt->remote_count; i++) {
		if (pkt->remotes[i].distance_mm == 0u)
			continue;
		a->dist_id[a->dist_count] = pkt->remotes[i].anchor;
		a->dist_mm[a->dist_count] = pkt->remotes[i].distance_mm;
		a->dist_count++;
	}
}

/* Sequence and clock bookkeeping of anchor a for its new packet. Returns 1 when the packet's
 * times can be trusted for a TDoA, 0 when not, -1 when the packet is to be dropped. */
static int tdoa_tag_track(struct tdoa_tag *t, struct tdoa_tag_anchor *a, const struct proto_uwb_tdoa *pkt,
			  uwb_ts rx_ts, uwbloc_time_us now)
{
	bool has_time = (pkt->flags & PROTO_TDOA_FLAG_TX_TIME) != 0u;
	uint8_t dseq = (uint8_t)(pkt->hdr.seq - a->seq);
	bool older = dseq == 0u || dseq >= 128u;
	if (older) {
		if ((has_time && a->tx_valid && twr_interval(a->tx_ts, pkt->tx_time) <= TDOA_CLOCK_MAX_INTERVAL) ||
		    (!has_time && dseq == 0u)) {
			t->count.reordered++;
			return -1;
		}
	}
	if (older || !has_time || !a->tx_valid) { /* the anchor restarted, or has no time yet */
		if (older || (a->tx_valid && !has_time))
			t->count.restarts++;
		tdoa_clock_reset(&a->clock);
		tdoa_tag_store(a, pkt, rx_ts, now);
		return 0;
	}
	uint64_t remote = twr_interval(pkt->tx_time, a->tx_ts);
	uint64_t local = twr_interval(rx_ts, a->rx_ts);
	bool was = a->clock.samples > 0u;
	enum tdoa_clock_result r = tdoa_clock_update(&a->clock, remote, local, t->cfg.clock_gate_ticks);
	if (r == TDOA_CLOCK_OUTLIER) {
		/* keep the last good packet as the base: one bad timestamp costs one packet */
		t->count.clock_outliers++;
		return 0;
	}
	if (was && a->clock.samples <= 1u)
		t->count.restarts++;
	tdoa_tag_store(a, pkt, rx_ts, now);
	return r == TDOA_CLOCK_GOOD ? 1 : 0;
}

int tdoa_tag_on_packet(struct tdoa_tag *t, const struct proto_uwb_tdoa *pkt, uwb_ts rx_ts, uwbloc_time_us now)
{
	if (t == NULL || pkt == NULL)
		return UWBLOC_ERR_ARG;
	rx_ts &= UWB_TS_MASK;
	struct tdoa_tag_anchor *a = tdoa_tag_find(t, pkt->anchor);
	int usable;
	if (a == NULL) {
		a = tdoa_tag_slot(t);
		*a = (struct tdoa_tag_anchor){.used = true, .id = pkt->anchor};
		tdoa_tag_store(a, pkt, rx_ts, now);
		usable = 0;
	} else {
		usable = tdoa_tag_track(t, a, pkt, rx_ts, now);
		if (usable < 0)
			return 0;
	}
	a->packets++;
	tdoa_tag_store_distances(a, pkt);
	if (usable == 0)
		return 0;

	/* The reference: the anchor whose packet both A and the tag heard most recently (one
	 * slot back when nothing was lost), so the clock ratio bridges the shortest time. */
	const struct tdoa_tag_anchor *b = NULL;
	uint64_t span = TDOA_TAG_MAX_SPAN;
	uint32_t held = 0;
	uint16_t baseline = 0;
	uint32_t tx32 = (uint32_t)(pkt->tx_time & 0xFFFFFFFFu);
	for (size_t i = 0; i < pkt->remote_count; i++) {
		const struct proto_tdoa_remote *e = &pkt->remotes[i];
		if (e->anchor == pkt->anchor)
			continue;
		const struct tdoa_tag_anchor *c = tdoa_tag_find(t, e->anchor);
		if (c == NULL || c->seq != e->seq)
			continue;
		uint64_t s = twr_interval(rx_ts, c->rx_ts);
		uint32_t h = tdoa_interval32(tx32, e->rx_time);
		uint16_t mm = e->distance_mm != 0u ? e->distance_mm : tdoa_tag_reported_distance(c, pkt->anchor);
		if (s == 0u || s >= span || h >= (uint32_t)TDOA_TAG_MAX_SPAN || mm == 0u)
			continue;
		b = c;
		span = s;
		held = h;
		baseline = mm;
	}
	if (b == NULL) {
		t->count.no_reference++;
		return 0;
	}
	/* Q10 ticks: span < 2^31, held + tof < 2^32, so every term is below 2^42 */
	int64_t on_a = ((int64_t)held << TDOA_Q) + tdoa_mm_to_ticks_q(baseline);
	int64_t tdoa_q = ((int64_t)span << TDOA_Q) - tdoa_clock_to_local_q(&a->clock, on_a);
	int64_t limit_um = ((int64_t)baseline + (int64_t)t->cfg.max_excess_mm) * 1000;
	if (tdoa_q > TDOA_MAX_TDOA_Q || tdoa_q < -TDOA_MAX_TDOA_Q) {
		t->count.implausible++;
		return 0;
	}
	int32_t um = tdoa_ticks_q_to_um(tdoa_q);
	if (um > limit_um || um < -limit_um) {
		t->count.implausible++;
		return 0;
	}
	int err = tdoa_table_add(&t->table, b->id, a->id, um, now); /* d(A) - d(B) */
	if (err < 0)
		return err;
	a->tdoas++;
	t->count.tdoas++;
	return 1;
}

uwbloc_time_us tdoa_tag_on_event(struct tdoa_tag *t, enum radio_event ev, uwbloc_time_us now)
{
	if (t == NULL)
		return UWBLOC_NEVER;
	if (ev == RADIO_EVENT_PACKET_RECEIVED) {
		uint8_t frame[PROTO_UWB_MAX_SIZE];
		int len = t->radio.ops->rx_read(t->radio.user, frame, sizeof frame);
		struct proto_uwb_tdoa pkt;
		t->count.frames++;
		uwb_ts rx_ts = 0;
		if (len < 0 || proto_uwb_tdoa_decode(&pkt, frame, (size_t)len) != UWBLOC_OK ||
		    pkt.hdr.pan_id != t->cfg.pan_id)
			t->count.ignored++;
		else if (t->radio.ops->rx_timestamp(t->radio.user, &rx_ts) < 0)
			t->count.radio_errors++;
		else
			(void)tdoa_tag_on_packet(t, &pkt, rx_ts, now);
	}
	/* A receiver the radio refused is retried: a listening tag must never stay deaf. */
	if (t->radio.ops->rx_start(t->radio.user) < 0) {
		t->count.radio_errors++;
		return now + PROTO_PARAM_RADIO_RETRY_US;
	}
	return UWBLOC_NEVER;
}
