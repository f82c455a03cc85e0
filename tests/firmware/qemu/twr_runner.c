/* Runs the core's DS-TWR arithmetic (firmware/common/src/twr.c) on the Cortex-M4 over the
 * vectors the test generated (vectors.h), printing one line per result for the test to compare
 * with the host build; 64-bit products and divisions go through libgcc here, unlike on x86.
 * 64-bit values are printed as 16 hex digits (two's complement), which needs no long long
 * support in the C library's printf. */
#include <stdio.h>

#include "uwbloc/twr.h"
#include "vectors.h"

static void print_u64(const char *tag, size_t i, uint64_t v)
{
	printf("%s %u %08lx%08lx\n", tag, (unsigned)i, (unsigned long)(v >> 32),
	       (unsigned long)(v & 0xFFFFFFFFu));
}

int main(void)
{
	for (size_t i = 0; i < sizeof distance_vectors / sizeof distance_vectors[0]; i++) {
		const struct distance_vector *v = &distance_vectors[i];
		struct twr_intervals iv = {v->round1, v->reply1, v->round2, v->reply2};
		int32_t mm = 0;
		int rc = twr_distance_mm(&iv, v->antenna_delay, &mm);
		printf("D %u %d %ld\n", (unsigned)i, rc, (long)(rc == 0 ? mm : 0));
	}
	for (size_t i = 0; i < sizeof interval_vectors / sizeof interval_vectors[0]; i++) {
		const struct interval_vector *v = &interval_vectors[i];
		print_u64("I", i, twr_interval(v->later, v->earlier));
	}
	for (size_t i = 0; i < sizeof tick_vectors / sizeof tick_vectors[0]; i++)
		print_u64("T", i, (uint64_t)twr_ticks_to_mm(tick_vectors[i]));
	printf("done\n");
	return 0;
}
