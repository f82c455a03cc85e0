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

/* n * MM_NUM / (d * MM_DEN), rounded half up, exact for every n < 2^64 and 1 <= d <= 2^34
 * (UINT64_MAX if the result does not fit): n / d and every quotient by MM_DEN are split into
 * quotient and remainder, so no intermediate product leaves 64 bits (libgcc does the 64-bit
 * divisions on the Cortex-M4). With q = n / d = a * MM_DEN + b and r = n % d:
 *   n * NUM / (d * DEN) = a * NUM + (b * NUM) / DEN + (r * NUM) / (d * DEN). */
static uint64_t twr_ratio_to_mm(uint64_t n, uint64_t d)
{
	uint64_t q = n / d, r = n % d;
	uint64_t a = q / MM_DEN, b = q % MM_DEN;
	uint64_t bc = b * MM_NUM; /* < 2^26 * 2^29 */
	uint64_t rc = r * MM_NUM; /* < 2^34 * 2^29 */
	uint64_t t = bc % MM_DEN + rc / d; /* < MM_DEN + MM_NUM */
	uint64_t whole = bc / MM_DEN + t / MM_DEN;
	/* what is left, in units of 1 / (d * MM_DEN): < d * MM_DEN <= 2^60 */
	uint64_t frac = (t % MM_DEN) * d + rc % d;
	if (2u * frac >= d * MM_DEN)
		whole++;
	if (a > (UINT64_MAX - whole) / MM_NUM)
		return UINT64_MAX;
	return a * MM_NUM + whole;
}

/* |v| without overflow at INT64_MIN. */
static uint64_t twr_magnitude(int64_t v)
{
	return v < 0 ? (uint64_t)(-(v + 1)) + 1u : (uint64_t)v;
}

int64_t twr_ticks_to_mm(int64_t ticks)
{
	uint64_t mm = twr_ratio_to_mm(twr_magnitude(ticks), 1u);
	if (mm > (uint64_t)INT64_MAX) /* beyond 2^63 / 4.69 ticks: saturate */
		return ticks < 0 ? -INT64_MAX : INT64_MAX;
	return ticks < 0 ? -(int64_t)mm : (int64_t)mm;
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
	uint64_t mm = twr_ratio_to_mm(twr_magnitude(n2), d2);
	if (mm > (uint64_t)INT32_MAX)
		return UWBLOC_ERR_OVERFLOW;
	*distance_mm = n2 < 0 ? -(int32_t)mm : (int32_t)mm;
	return UWBLOC_OK;
}
