/* Platform hooks of the portable core: the standard integer types, the time base and the
 * protocol version the core was written against. */
#ifndef UWBLOC_PORT_H
#define UWBLOC_PORT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Spec version this core was written against; the generated headers #error on a mismatch.
 * Overridable only so a test can prove the guard fires. */
#ifndef UWBLOC_CORE_EXPECTS_PROTO
#define UWBLOC_CORE_EXPECTS_PROTO 6
#endif

/* Time is passed in by the platform: microseconds of a monotonic clock. */
typedef uint64_t uwbloc_time_us;

/* Returned by an engine that waits for no deadline. */
#define UWBLOC_NEVER UINT64_MAX

#endif
