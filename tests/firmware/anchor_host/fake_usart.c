/* usart.h for the host: the anchor's serial link code (host_link.c, base_station.c) runs on the
 * PC against byte queues the test fills and drains, instead of USART2. */
#include <string.h>

#include "usart.h"

#define FAKE_CAP 4096u

static struct {
	uint8_t rx[FAKE_CAP], tx[FAKE_CAP];
	size_t rx_head, rx_tail, tx_len, tx_cap;
	uint32_t tx_dropped;
} fake = {.tx_cap = FAKE_CAP};

void usart_init(uint32_t baud)
{
	(void)baud;
}

bool usart_rx_ready(void)
{
	return fake.rx_tail != fake.rx_head;
}

bool usart_rx_pop(uint8_t *byte)
{
	if (fake.rx_tail == fake.rx_head)
		return false;
	*byte = fake.rx[fake.rx_tail++];
	return true;
}

bool usart_tx_push(const uint8_t *data, size_t len)
{
	if (len > fake.tx_cap - fake.tx_len) {
		fake.tx_dropped++;
		return false;
	}
	memcpy(fake.tx + fake.tx_len, data, len);
	fake.tx_len += len;
	return true;
}

struct usart_stats usart_stats(void)
{
	return (struct usart_stats){.rx_overflows = 0, .tx_dropped = fake.tx_dropped};
}

/* --- for the test */

void fake_usart_feed(const uint8_t *data, size_t len)
{
	memmove(fake.rx, fake.rx + fake.rx_tail, fake.rx_head - fake.rx_tail);
	fake.rx_head -= fake.rx_tail;
	fake.rx_tail = 0;
	memcpy(fake.rx + fake.rx_head, data, len);
	fake.rx_head += len;
}

size_t fake_usart_take(uint8_t *out, size_t cap)
{
	size_t n = fake.tx_len < cap ? fake.tx_len : cap;
	memcpy(out, fake.tx, n);
	memmove(fake.tx, fake.tx + n, fake.tx_len - n);
	fake.tx_len -= n;
	return n;
}

void fake_usart_limit_tx(size_t cap)
{
	fake.tx_cap = cap < FAKE_CAP ? cap : FAKE_CAP;
}
