/* USART2 at 115200 8N1 on the ST-LINK virtual COM port, interrupt driven in both directions
 * so a frame to the host never stalls the radio's event loop. */
#ifndef ANCHOR_USART_H
#define ANCHOR_USART_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

struct usart_stats {
	uint32_t rx_overflows; /* bytes lost: receive ring full, or the hardware overran */
	uint32_t tx_dropped;   /* frames refused: transmit ring full */
};

void usart_init(uint32_t baud);
/* Whether a received byte is waiting. */
bool usart_rx_ready(void);
/* Next received byte, if any. */
bool usart_rx_pop(uint8_t *byte);
/* Queue all of data[0..len) or nothing; false when it does not fit. */
bool usart_tx_push(const uint8_t *data, size_t len);
struct usart_stats usart_stats(void);

#endif
