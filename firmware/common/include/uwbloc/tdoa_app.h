/* The app-channel side of the TDoA table (docs/tdoa.md): `app_poll` with what = TDOA. Page 0
 * latches the table and reports the first four fresh pairs, pages 1.. the following ones of
 * the same latch, so the host asks for page 0 and then for ceil(fresh_total / 4) - 1 more. */
#ifndef UWBLOC_TDOA_APP_H
#define UWBLOC_TDOA_APP_H

#include "uwbloc/tdoa_table.h"

/* One page of the latched table into reply[0..cap); returns its length, an app_error reply
 * for a page beyond the latch, or a negative error when no reply fits. */
int tdoa_app_page(struct tdoa_table *t, uint8_t page, uint8_t *reply, size_t cap, uwbloc_time_us now);
/* Answer request[0..len) (an app_poll for the TDoA table) into reply[0..cap): its length, or
 * an app_error reply for any other request. */
int tdoa_app_handle(struct tdoa_table *t, const uint8_t *request, size_t len, uint8_t *reply, size_t cap,
		    uwbloc_time_us now);

#endif
