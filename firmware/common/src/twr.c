/* DS-TWR in exact integer arithmetic. The asymmetric formula (seed eq. 2.1) cancels the clock
 * offset between tag and anchor to first order, so reply times need not be equal or fixed. */
#include "uwbloc/twr.h"

#include "uwbloc/proto/proto_common.h"

/* mm per tick = SPEED_OF_LIGHT_MPS * 1000 / TICK_HZ, kept as the exact ratio C / M. */
#define MM_NUM ((uint64_t)PROTO_SPEED_OF_LIGHT_MPS)
#define MM_DEN ((uint64_t)(PROTO_TICK_HZ / 1000u))

uint64_t twr_interval(uwb_ts later, uwb_ts earlier)
{
	return (later - earlier) & UWB_TS_MASK;
}

/* round(n / d * MM_NUM / MM_DEN) for n >= 0, d > 0, d < 2^34: split n / d into quotient and
 * remainder so no product leaves 64 bits. */
static uint64_t twr_ratio_to_mm(uint64_t n, uint64_t d)
{
	uint64_t q = n / d;
	uint64_t r = n % d;
	uint64_t scaled = q * MM_NUM + (r * MM_NUM) / d; /* r * MM_NUM < 2^34 * 2^29 */
	return (scaled + MM_DEN / 2u) / MM_DEN;
}

int64_t twr_ticks_to_mm(int64_t ticks)
{
	uint64_t mag = ticks < 0 ? (uint64_t)(-(ticks + 1)) + 1u : (uint64_t)ticks;
	int64_t mm = (int64_t)twr_ratio_to_mm(mag, 1u);
	return ticks < 0 ? -mm : mm;
}

int twr_distance_mm(const struct twr_intervals *iv, int32_t antenna_delay_ticks, int32_t *distance_mm)
{
	if (iv == NULL || distance_mm == NULL)
		return UWBLOC_ERR_ARG;
	/* A delay beyond 2^20 ticks (4.9 km) is a configuration error, and would overflow below. */
	if (antenna_delay_ticks > TWR_MAX_ANTENNA_DELAY || antenna_delay_ticks < -TWR_MAX_ANTENNA_DELAY)
		return UWBLOC_ERR_ARG;
	if (iv->round1 > TWR_MAX_INTERVAL || iv->reply1 > TWR_MAX_INTERVAL ||
	    iv->round2 > TWR_MAX_INTERVAL || iv->reply2 > TWR_MAX_INTERVAL)
		return UWBLOC_ERR_OVERFLOW;

	/* Each interval < 2^30, so products < 2^60 and the sum < 2^32: all exact in int64. */
	int64_t num = (int64_t)(iv->round1 * iv->round2) - (int64_t)(iv->reply1 * iv->reply2);
	int64_t den = (int64_t)(iv->round1 + iv->round2 + iv->reply1 + iv->reply2);
	if (den == 0)
		return UWBLOC_ERR_RANGE;
	/* tof - delay = (2 num - 2 delay den) / (2 den), one rounding at the very end. */
	int64_t n2 = 2 * num - 2 * (int64_t)antenna_delay_ticks * den;
	uint64_t d2 = 2u * (uint64_t)den;
	uint64_t mag = n2 < 0 ? (uint64_t)(-(n2 + 1)) + 1u : (uint64_t)n2;
	int64_t mm = (int64_t)twr_ratio_to_mm(mag, d2);
	if (mm > INT32_MAX)
		return UWBLOC_ERR_OVERFLOW;
	*distance_mm = (int32_t)(n2 < 0 ? -mm : mm);
	return UWBLOC_OK;
}
