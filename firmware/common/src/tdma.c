/* TWR time slots: the anchor's schedule on its own clock, the tag's view of it (tdma.h). */
#include "uwbloc/tdma.h"

#include "uwbloc/proto/proto_uwb.h"

/* An anchor's tolerance must not reach into the neighbouring superframe's slots. */
_Static_assert(PROTO_PARAM_TDMA_GUARD_US >= PROTO_PARAM_TDMA_TOLERANCE_US, "guard below tolerance");
_Static_assert(PROTO_PARAM_TDMA_EXCHANGE_US >= PROTO_PARAM_TDMA_TOLERANCE_US, "exchange budget below tolerance");
_Static_assert(PROTO_PARAM_TDMA_SLOT_US > PROTO_PARAM_TDMA_GUARD_US + PROTO_PARAM_TDMA_EXCHANGE_US,
	       "a slot must hold one exchange");
_Static_assert(PROTO_PARAM_TDMA_EXCHANGE_US > PROTO_PARAM_TDMA_FINAL_CUTOFF_US, "cutoff after the PING");
_Static_assert((uint64_t)PROTO_MAX_SLOTS * PROTO_PARAM_TDMA_SLOT_US < PROTO_PHASE_UNKNOWN, "phases fit 32 bits");

/* DW1000 ticks per 10 us (63897.6 ticks per us). */
#define TDMA_TICKS_PER_10US (PROTO_TICK_HZ / 100000u)
#define TDMA_HALF_WRAP ((UWB_TS_MASK >> 1) + 1u)

static uint64_t tdma_ticks_of_us(uint64_t us)
{
	return us * TDMA_TICKS_PER_10US / 10u;
}

static uint32_t tdma_us_of_ticks(uint64_t ticks)
{
	return (uint32_t)(ticks * 10u / TDMA_TICKS_PER_10US);
}

struct tdma_window tdma_window_of(uint8_t slot)
{
	uint32_t start = (uint32_t)slot * PROTO_PARAM_TDMA_SLOT_US;
	return (struct tdma_window){
		.first_us = start + PROTO_PARAM_TDMA_GUARD_US,
		.last_us = start + PROTO_PARAM_TDMA_SLOT_US - PROTO_PARAM_TDMA_EXCHANGE_US,
	};
}

uint32_t tdma_frame_us(uint8_t slot_count)
{
	return (uint32_t)slot_count * PROTO_PARAM_TDMA_SLOT_US;
}

/* a - b within a superframe of frame_us, as a signed difference in (-frame/2, frame/2]. */
static int32_t tdma_phase_diff(uint32_t a, uint32_t b, uint32_t frame_us)
{
	uint32_t d = (a + frame_us - b % frame_us) % frame_us;
	return d > frame_us / 2u ? (int32_t)d - (int32_t)frame_us : (int32_t)d;
}

/* --- anchor */

/* The schedule's phase of radio time rx_ts; moves the origin to the latest superframe start. */
static uint32_t tdma_schedule_phase(struct tdma_schedule *s, uwb_ts rx_ts)
{
	uint64_t elapsed = (rx_ts - s->origin) & UWB_TS_MASK;
	if (elapsed >= TDMA_HALF_WRAP) { /* before the origin (it was corrected past rx_ts): step back */
		uint64_t back = ((UWB_TS_MASK + 1u - elapsed) / s->frame_ticks + 1u) * s->frame_ticks;
		s->origin = (s->origin - back) & UWB_TS_MASK;
		elapsed = (rx_ts - s->origin) & UWB_TS_MASK;
	}
	uint64_t whole = elapsed / s->frame_ticks * s->frame_ticks;
	s->origin = (s->origin + whole) & UWB_TS_MASK;
	return tdma_us_of_ticks(elapsed - whole);
}

/* Start the schedule afresh so that radio time rx_ts is at `phase_us` (the PING's word). */
static void tdma_schedule_adopt(struct tdma_schedule *s, uint8_t slot_count, uwb_ts rx_ts, uint32_t phase_us,
				uwbloc_time_us now)
{
	*s = (struct tdma_schedule){
		.valid = true, .slot_count = slot_count, .frame_ticks = tdma_ticks_of_us(tdma_frame_us(slot_count)),
		.origin = (rx_ts - tdma_ticks_of_us(phase_us)) & UWB_TS_MASK, .accepted_us = now,
	};
}

static bool tdma_window_holds(struct tdma_window w, uint32_t phase_us)
{
	return phase_us + PROTO_PARAM_TDMA_TOLERANCE_US >= w.first_us &&
	       phase_us <= w.last_us + PROTO_PARAM_TDMA_TOLERANCE_US;
}

enum tdma_verdict tdma_schedule_judge(struct tdma_schedule *s, const struct tdma_claim *ping, uwb_ts rx_ts,
				      uwbloc_time_us now, uint32_t *phase_us)
{
	*phase_us = PROTO_PHASE_UNKNOWN;
	if (s->valid && now - s->accepted_us > PROTO_PARAM_TDMA_ANCHOR_HOLD_US)
		s->valid = false; /* the crystals may have drifted a guard apart since */
	if (ping->slot_count == 0u)
		return s->valid ? TDMA_VERDICT_REFUSE : TDMA_VERDICT_FREE;
	if (ping->slot_count > PROTO_MAX_SLOTS || ping->slot >= ping->slot_count)
		return TDMA_VERDICT_REFUSE;
	uint32_t frame_us = tdma_frame_us(ping->slot_count);
	struct tdma_window w = tdma_window_of(ping->slot);
	bool claimed = ping->phase_us < frame_us;
	if (!s->valid) {
		/* The first slotted PING's word: its belief, or (founding) the start of its window. */
		uint32_t at = claimed ? ping->phase_us : w.first_us;
		tdma_schedule_adopt(s, ping->slot_count, rx_ts, at, now);
		*phase_us = at;
		return TDMA_VERDICT_ANSWER;
	}
	uint32_t phase = ping->slot_count == s->slot_count ? tdma_schedule_phase(s, rx_ts) : PROTO_PHASE_UNKNOWN;
	if (phase == PROTO_PHASE_UNKNOWN || !tdma_window_holds(w, phase)) {
		/* Out of slot by our schedule. If the tags keep saying otherwise, ours is the odd one. */
		if (!claimed || !tdma_window_holds(w, ping->phase_us) ||
		    ++s->disputes < PROTO_PARAM_TDMA_ANCHOR_DISPUTES)
			return TDMA_VERDICT_REFUSE;
		tdma_schedule_adopt(s, ping->slot_count, rx_ts, ping->phase_us, now);
		*phase_us = ping->phase_us;
		return TDMA_VERDICT_ANSWER;
	}
	if (claimed) {
		/* Follow the tag a little: it holds the other anchors' view (bounded, so one wrong
		 * belief cannot drag the schedule). */
		int32_t err = tdma_phase_diff(ping->phase_us, phase, frame_us);
		const int32_t tol = (int32_t)PROTO_PARAM_TDMA_TOLERANCE_US;
		err = err > tol ? tol : err < -tol ? -tol : err;
		uint64_t shift = tdma_ticks_of_us((uint64_t)(err < 0 ? -err : err)) >> PROTO_PARAM_TDMA_ANCHOR_GAIN_SHIFT;
		s->origin = (err > 0 ? s->origin - shift : s->origin + shift) & UWB_TS_MASK;
	}
	s->accepted_us = now;
	s->disputes = 0u;
	*phase_us = phase;
	return TDMA_VERDICT_ANSWER;
}

/* --- tag */

static uint32_t tdma_tag_random(struct tdma_tag *t)
{
	uint32_t x = t->rng; /* xorshift32: spreads the tags' listening times */
	x ^= x << 13;
	x ^= x >> 17;
	x ^= x << 5;
	t->rng = x;
	return x;
}

int tdma_tag_init(struct tdma_tag *t, uint8_t slot, uint8_t slot_count, bool follow, uint8_t address_slot,
		  uint32_t seed)
{
	if (t == NULL)
		return UWBLOC_ERR_ARG;
	if (slot_count > PROTO_MAX_SLOTS || (slot_count > 0u && slot >= slot_count))
		return UWBLOC_ERR_RANGE;
	*t = (struct tdma_tag){
		.slot = slot_count > 0u ? slot : 0u, .slot_count = slot_count, .address_slot = address_slot,
		.follow = follow, .state = slot_count > 0u ? TDMA_TAG_LISTEN : TDMA_TAG_OFF,
		.rng = seed != 0u ? seed : 0x9E3779B9u,
	};
	return UWBLOC_OK;
}

/* Without slots, following: how long to listen for a room's: its longest superframe and a slot, so
 * an exchange of every tag that ranges in it falls inside. */
#define TDMA_JOIN_LISTEN_US (((uint64_t)PROTO_MAX_SLOTS + 1u) * PROTO_PARAM_TDMA_SLOT_US)

bool tdma_tag_listening(const struct tdma_tag *t, uwbloc_time_us now)
{
	if (t->state == TDMA_TAG_LISTEN)
		return true;
	return t->state == TDMA_TAG_OFF && t->follow && (t->listen_until_us == 0u || now < t->listen_until_us);
}

static void tdma_tag_listen(struct tdma_tag *t, uwbloc_time_us now)
{
	/* Any ranging tag is heard within a superframe; two silent ones and a random part (so
	 * tags switched on together do not found at once) mean nobody holds the schedule. */
	uint32_t frame = tdma_frame_us(t->slot_count);
	t->state = TDMA_TAG_LISTEN;
	t->heard_ping = false;
	t->misses = 0u;
	t->listen_until_us = now + 2u * (uint64_t)frame + tdma_tag_random(t) % frame + 1u;
}

static uint32_t tdma_tag_phase(const struct tdma_tag *t, uwbloc_time_us now)
{
	uint32_t frame = tdma_frame_us(t->slot_count);
	if (now >= t->sample_us)
		return (uint32_t)((t->sample_phase_us + (now - t->sample_us)) % frame);
	uint32_t back = (uint32_t)((t->sample_us - now) % frame);
	return (t->sample_phase_us + frame - back) % frame;
}

uwbloc_time_us tdma_tag_next_start(struct tdma_tag *t, uwbloc_time_us now)
{
	if (t->state == TDMA_TAG_OFF) {
		if (!t->follow)
			return now;
		if (t->listen_until_us == 0u)
			t->listen_until_us = now + TDMA_JOIN_LISTEN_US;
		return t->listen_until_us > now ? t->listen_until_us : now;
	}
	if (t->state != TDMA_TAG_LISTEN && now - t->synced_us > PROTO_PARAM_TDMA_TAG_HOLD_US)
		tdma_tag_listen(t, now);
	if (t->state == TDMA_TAG_LISTEN) {
		if (t->listen_until_us == 0u)
			tdma_tag_listen(t, now);
		return t->listen_until_us > now ? t->listen_until_us : now;
	}
	struct tdma_window w = tdma_window_of(t->slot);
	/* An overheard schedule is late by our own transmit lag at most: aim at the slot's middle. */
	uint32_t first = t->state == TDMA_TAG_HEARD ? w.first_us + (w.last_us - w.first_us) / 2u : w.first_us;
	uint32_t phase = tdma_tag_phase(t, now);
	if (phase >= first && phase <= w.last_us)
		return now;
	uint32_t frame = tdma_frame_us(t->slot_count);
	return now + (first + frame - phase) % frame;
}

struct tdma_claim tdma_tag_claim(const struct tdma_tag *t, uwbloc_time_us now)
{
	struct tdma_claim c = {.slot = t->slot, .slot_count = t->slot_count, .phase_us = PROTO_PHASE_UNKNOWN};
	if (t->state == TDMA_TAG_SYNCED)
		c.phase_us = tdma_tag_phase(t, now);
	return c;
}

uwbloc_time_us tdma_tag_final_cutoff(const struct tdma_tag *t, uwbloc_time_us started_us)
{
	if (t->state != TDMA_TAG_SYNCED && t->state != TDMA_TAG_HEARD)
		return UWBLOC_NEVER; /* founding: the anchor places this PING where the exchange fits */
	uint32_t phase = tdma_tag_phase(t, started_us);
	uint32_t slot_end = ((uint32_t)t->slot + 1u) * PROTO_PARAM_TDMA_SLOT_US;
	if (phase >= slot_end) /* not in our slot: send no FINAL at all */
		return started_us;
	uint32_t left = slot_end - phase;
	return left > PROTO_PARAM_TDMA_FINAL_CUTOFF_US ? started_us + (left - PROTO_PARAM_TDMA_FINAL_CUTOFF_US)
						     : started_us;
}

void tdma_tag_ping_sent(struct tdma_tag *t, uwbloc_time_us lag_us)
{
	t->tx_lag_us = lag_us > UINT32_MAX ? UINT32_MAX : (uint32_t)lag_us;
}

void tdma_tag_exchange_done(struct tdma_tag *t, const struct tdma_claim *answer, uwbloc_time_us started_us,
			    uwbloc_time_us now)
{
	if (t->state == TDMA_TAG_OFF) {
		/* Following: anchors that stopped answering may be running slots now; listen again. */
		t->misses = answer != NULL ? 0u : (uint8_t)(t->misses + 1u);
		if (t->follow && t->misses >= PROTO_PARAM_TDMA_TAG_LOST_RANGINGS) {
			t->misses = 0u;
			t->listen_until_us = now + TDMA_JOIN_LISTEN_US;
		}
		return;
	}
	if (answer != NULL && answer->slot_count == t->slot_count && answer->phase_us < tdma_frame_us(t->slot_count)) {
		t->sample_us = started_us;
		t->sample_phase_us = answer->phase_us;
		t->synced_us = now;
		t->misses = 0u;
		t->state = TDMA_TAG_SYNCED;
		return;
	}
	if (t->state == TDMA_TAG_LISTEN || ++t->misses >= PROTO_PARAM_TDMA_TAG_LOST_RANGINGS)
		tdma_tag_listen(t, now);
}

void tdma_tag_overheard(struct tdma_tag *t, const uint8_t *frame, size_t len, uwbloc_time_us now)
{
	struct proto_mac_header hdr;
	if (!tdma_tag_listening(t, now) || proto_uwb_peek_header(&hdr, frame, len) < 0)
		return;
	int type = proto_uwb_peek_type(frame, len);
	if (type == PROTO_UWB_TYPE_PING) {
		struct proto_uwb_ping ping;
		if (proto_uwb_ping_decode(&ping, frame, len) < 0 || ping.slot_count == 0u)
			return;
		if (t->state == TDMA_TAG_OFF) { /* the room runs slots: join it in our address's slot */
			t->slot_count = ping.slot_count;
			t->slot = (uint8_t)(t->address_slot % ping.slot_count);
			tdma_tag_listen(t, now);
		}
		if (ping.slot_count != t->slot_count)
			return;
		t->heard_ping = true;
		t->heard_src = hdr.src;
		t->heard_seq = hdr.seq;
		t->heard_us = now;
	} else if (type == PROTO_UWB_TYPE_ANSWER && t->heard_ping) {
		struct proto_uwb_answer answer;
		if (proto_uwb_answer_decode(&answer, frame, len) < 0 || hdr.dst != t->heard_src ||
		    hdr.seq != t->heard_seq || answer.slot_count != t->slot_count ||
		    answer.phase_us >= tdma_frame_us(t->slot_count))
			return;
		/* The heard PING's RMARKER was where the anchor says; a PING of ours started one
		 * transmit lag before we heard that one end would land there too. */
		t->sample_us = t->heard_us - t->tx_lag_us;
		t->sample_phase_us = answer.phase_us;
		t->synced_us = now;
		t->misses = 0u;
		t->state = TDMA_TAG_HEARD;
	}
}
