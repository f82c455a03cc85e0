/* Time arithmetic of TDoA (docs/tdoa.md): one remote clock's rate against the local one, and
 * the conversions between ticks and lengths, in exact integer / fixed-point arithmetic. No
 * float: the Crazyflie's FPU is single precision, far too coarse for 40-bit timestamps.
 *
 * A remote clock's skew s is its rate error against the local clock: an interval of r remote
 * ticks lasts r (1 + s) local ticks. s is held in units of 2^-40 (9.1e-13), so the correction
 * of one 67 ms interval is exact to a thousandth of a tick. */
#ifndef UWBLOC_TDOA_CLOCK_H
#define UWBLOC_TDOA_CLOCK_H

#include "uwbloc/radio.h"

#define TDOA_SKEW_BITS 40
/* Sub-tick fraction bits of the TDoA arithmetic: Q10 ticks, 4.6 um. */
#define TDOA_Q 10
/* Longest interval between two packets of one clock the skew is estimated over (2^33 ticks,
 * 134 ms); longer gaps restart the estimate. */
#define TDOA_CLOCK_MAX_INTERVAL ((uint64_t)1 << 33)
/* Skews beyond +-244 ppm (2^-12) are not a crystal's: a reboot or a corrupted timestamp. */
#define TDOA_CLOCK_MAX_SKEW_SHIFT 12
#define TDOA_CLOCK_BUCKET_MAX 4

enum tdoa_clock_result {
	TDOA_CLOCK_GOOD = 0,     /* the interval agrees with the estimate: the clock is usable */
	TDOA_CLOCK_LEARNING = 1, /* first interval of a new estimate: not usable yet */
	TDOA_CLOCK_OUTLIER = 2,  /* the interval disagrees: this packet's times are suspect */
};

struct tdoa_clock {
	int64_t skew; /* units of 2^-40 */
	uint16_t samples; /* intervals in the estimate; 0 = none */
	uint8_t bucket;   /* leaky bucket: agreeing intervals banked against outliers */
};

void tdoa_clock_reset(struct tdoa_clock *c);
/* One interval between two packets of the remote clock: `remote` ticks by its own timestamps,
 * `local` ticks by the local ones. An interval whose end disagrees with the prediction by more
 * than gate_ticks is an outlier; outliers spend the bucket, and with the bucket empty the next
 * one restarts the estimate (the remote clock jumped). An impossible skew, or an interval of
 * 0 or beyond TDOA_CLOCK_MAX_INTERVAL, restarts it at once and returns TDOA_CLOCK_LEARNING
 * with samples = 0. */
enum tdoa_clock_result tdoa_clock_update(struct tdoa_clock *c, uint64_t remote, uint64_t local,
					 uint32_t gate_ticks);
bool tdoa_clock_ready(const struct tdoa_clock *c);
/* A remote interval of remote_q Q10 ticks (0 <= remote_q < 2^52) on the local clock, Q10. */
int64_t tdoa_clock_to_local_q(const struct tdoa_clock *c, int64_t remote_q);
/* Skew in parts per billion (for statistics). */
int32_t tdoa_clock_skew_ppb(const struct tdoa_clock *c);

/* (later - earlier) modulo 2^32, for the low-32-bit receive times anchors report. */
uint32_t tdoa_interval32(uint32_t later, uint32_t earlier);
/* A length of `mm` millimetres as a time of flight in Q10 ticks (rounded). */
int64_t tdoa_mm_to_ticks_q(uint32_t mm);
/* Q10 ticks as micrometres (rounded), for |ticks_q| <= TDOA_MAX_TDOA_Q. */
#define TDOA_MAX_TDOA_Q ((int64_t)1 << (16 + TDOA_Q))
int32_t tdoa_ticks_q_to_um(int64_t ticks_q);

#endif
