/* Double-sided two-way ranging maths (seed eq. 2.1, DW1000 User Manual 12.3), exact in 64-bit
 * integers on 40-bit timestamps. */
#ifndef UWBLOC_TWR_H
#define UWBLOC_TWR_H

#include "uwbloc/radio.h"

/* Intervals above this are refused so every product fits a signed 64-bit integer
 * (2^30 ticks = 16.8 ms, far above any reply time). */
#define TWR_MAX_INTERVAL ((uint64_t)1 << 30)
#define TWR_MAX_ANTENNA_DELAY ((int32_t)1 << 20)

/* The four intervals of one exchange, in ticks. Tag: T1 PING tx, T4 ANSWER rx, T5 FINAL tx.
 * Anchor: T2 PING rx, T3 ANSWER tx, T6 FINAL rx. */
struct twr_intervals {
	uint64_t round1; /* T4 - T1, tag clock */
	uint64_t reply1; /* T3 - T2, anchor clock */
	uint64_t round2; /* T6 - T3, anchor clock */
	uint64_t reply2; /* T5 - T4, tag clock */
};

/* (later - earlier) modulo 2^40: correct across the counter wrap. */
uint64_t twr_interval(uwb_ts later, uwb_ts earlier);

/* Distance in millimetres, exactly rounded (half away from zero):
 *   tof = (round1*round2 - reply1*reply2) / (round1 + round2 + reply1 + reply2) - antenna_delay
 * antenna_delay_ticks is the one-way delay to remove from the time of flight (sender TX delay
 * plus receiver RX delay, averaged over both directions; 0 when the radios compensate).
 * Returns 0, UWBLOC_ERR_OVERFLOW when an interval exceeds TWR_MAX_INTERVAL, or UWBLOC_ERR_RANGE
 * when all intervals are zero. The result may be negative (devices closer than the antenna
 * delay error); judging plausibility is the caller's job. */
int twr_distance_mm(const struct twr_intervals *iv, int32_t antenna_delay_ticks, int32_t *distance_mm);

/* Millimetres for a time of flight of `ticks`, rounded half away from zero, exact for every
 * input whose result fits (beyond about 2^63 / 4.69 ticks it saturates at +-INT64_MAX). */
int64_t twr_ticks_to_mm(int64_t ticks);

#endif
