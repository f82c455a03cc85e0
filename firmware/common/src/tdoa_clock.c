/* Clock skew estimation and tick/length conversions for TDoA. Every product is bounded in the
 * comments so that it fits int64 on the Cortex-M4 (no 128-bit arithmetic there). */
#include "uwbloc/tdoa_clock.h"

#include "uwbloc/proto/proto_common.h"

#define SKEW_ONE ((int64_t)1 << TDOA_SKEW_BITS)
/* Averaging: a running mean of the first intervals, then an exponential one over ~8. Errors of
 * successive intervals telescope, so the mean of N intervals is as good as one interval N
 * times longer. */
#define SKEW_GAIN_MAX 8

static int64_t div_round(int64_t n, int64_t d) /* d > 0 */
{
	return n >= 0 ? (n + d / 2) / d : -((-n + d / 2) / d);
}

static int64_t abs64(int64_t v)
{
	return v < 0 ? -v : v;
}

void tdoa_clock_reset(struct tdoa_clock *c)
{
	if (c != NULL)
		*c = (struct tdoa_clock){0};
}

bool tdoa_clock_ready(const struct tdoa_clock *c)
{
	return c != NULL && c->samples >= 2u;
}

static enum tdoa_clock_result tdoa_clock_restart(struct tdoa_clock *c, int64_t candidate)
{
	c->skew = candidate;
	c->samples = 1;
	c->bucket = 0;
	return TDOA_CLOCK_LEARNING;
}

enum tdoa_clock_result tdoa_clock_update(struct tdoa_clock *c, uint64_t remote, uint64_t local,
					 uint32_t gate_ticks)
{
	if (c == NULL)
		return TDOA_CLOCK_OUTLIER;
	if (remote == 0u || remote > TDOA_CLOCK_MAX_INTERVAL || local > TDOA_CLOCK_MAX_INTERVAL) {
		tdoa_clock_reset(c);
		return TDOA_CLOCK_LEARNING;
	}
	int64_t r = (int64_t)remote;
	int64_t diff = (int64_t)local - r; /* |diff| <= 2^33 */
	if (abs64(diff) > (r >> TDOA_CLOCK_MAX_SKEW_SHIFT)) {
		tdoa_clock_reset(c);
		return TDOA_CLOCK_LEARNING;
	}
	/* |diff| <= 2^21, so diff * 2^40 <= 2^61 */
	int64_t candidate = div_round(diff * SKEW_ONE, r);
	if (c->samples == 0u)
		return tdoa_clock_restart(c, candidate);
	/* r <= 2^33, |skew| <= 2^28: the product stays below 2^61 */
	int64_t residual = diff - div_round(r * c->skew, SKEW_ONE);
	if (abs64(residual) > (int64_t)gate_ticks) {
		if (c->bucket > 0u) {
			c->bucket--;
			return TDOA_CLOCK_OUTLIER;
		}
		return tdoa_clock_restart(c, candidate);
	}
	int64_t gain = c->samples + 1 < SKEW_GAIN_MAX ? (int64_t)c->samples + 1 : SKEW_GAIN_MAX;
	c->skew += (candidate - c->skew) / gain;
	if (c->samples < UINT16_MAX)
		c->samples++;
	if (c->bucket < TDOA_CLOCK_BUCKET_MAX)
		c->bucket++;
	return c->samples >= 2u ? TDOA_CLOCK_GOOD : TDOA_CLOCK_LEARNING;
}

int64_t tdoa_clock_to_local_q(const struct tdoa_clock *c, int64_t remote_q)
{
	if (c == NULL || remote_q < 0)
		return remote_q;
	/* remote_q < 2^52 in two parts so each product with |skew| <= 2^28 fits: hi * skew <=
	 * 2^60, lo * skew <= 2^48. Each division truncates: < 2 units of 2^-10 tick in all. */
	int64_t hi = remote_q >> 20;
	int64_t lo = remote_q & (((int64_t)1 << 20) - 1);
	int64_t corr = hi * c->skew / ((int64_t)1 << 20) + lo * c->skew / SKEW_ONE;
	return remote_q + corr;
}

int32_t tdoa_clock_skew_ppb(const struct tdoa_clock *c)
{
	if (c == NULL)
		return 0;
	return (int32_t)div_round(c->skew * 1000000000, SKEW_ONE); /* |skew| <= 2^28: below 2^58 */
}

uint32_t tdoa_interval32(uint32_t later, uint32_t earlier)
{
	return later - earlier;
}

/* Ticks per millimetre = (TICK_HZ / 1000) / SPEED_OF_LIGHT_MPS; micrometres per tick =
 * SPEED_OF_LIGHT_MPS * 10 / (TICK_HZ / 10^5). */
#define TICKS_PER_M ((int64_t)(PROTO_TICK_HZ / 1000u))
#define C_MPS ((int64_t)PROTO_SPEED_OF_LIGHT_MPS)
#define TICK_HZ_1E5 ((int64_t)(PROTO_TICK_HZ / 100000u))

int64_t tdoa_mm_to_ticks_q(uint32_t mm)
{
	if (mm > UINT16_MAX)
		mm = UINT16_MAX;
	/* 2^16 * 2^26 * 2^10 = 2^52 */
	return div_round((int64_t)mm * TICKS_PER_M * ((int64_t)1 << TDOA_Q), C_MPS);
}

int32_t tdoa_ticks_q_to_um(int64_t ticks_q)
{
	if (ticks_q > TDOA_MAX_TDOA_Q)
		ticks_q = TDOA_MAX_TDOA_Q;
	if (ticks_q < -TDOA_MAX_TDOA_Q)
		ticks_q = -TDOA_MAX_TDOA_Q;
	/* 2^26 * 2^31.5: below 2^58 */
	return (int32_t)div_round(ticks_q * C_MPS * 10, TICK_HZ_1E5 * ((int64_t)1 << TDOA_Q));
}
