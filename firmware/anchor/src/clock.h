/* System clock (HSI 16 MHz -> PLL -> 84 MHz) and the SysTick time base. */
#ifndef ANCHOR_CLOCK_H
#define ANCHOR_CLOCK_H

#include <stdint.h>

/* SysTick's period: the longest a wait for an interrupt sleeps. */
#define CLOCK_TICK_US 1000u

void clock_init(void);
/* Microseconds since clock_init(): the `now` the engines are given. Safe with interrupts on
 * or off (but not from an interrupt of higher priority than SysTick). */
uint64_t clock_now_us(void);
void clock_delay_us(uint32_t us);

#endif
