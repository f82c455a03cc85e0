#include "usart.h"

#include "board.h"
#include "stm32f401.h"

/* Powers of two, so the indices wrap with a mask. RX holds a few frames of input, TX two
 * status frames' worth of output. */
#define RX_RING 128u
#define TX_RING 256u

/* Single producer, single consumer: the ISR owns one index of each ring, the main loop the
 * other, so no lock is needed beyond volatile. */
static struct {
	uint8_t rx[RX_RING];
	uint8_t tx[TX_RING];
	volatile uint32_t rx_head, rx_tail; /* head: written by the ISR */
	volatile uint32_t tx_head, tx_tail; /* tail: advanced by the ISR */
	volatile uint32_t rx_overflows;
	uint32_t tx_dropped;
} usart;

void USART2_IRQHandler(void);
void USART2_IRQHandler(void)
{
	uint32_t sr = USART2_SR;
	if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
		uint8_t b = (uint8_t)USART2_DR; /* reading DR also clears ORE */
		if (sr & USART_SR_ORE)
			usart.rx_overflows++;
		uint32_t head = usart.rx_head;
		if (head - usart.rx_tail < RX_RING) {
			usart.rx[head & (RX_RING - 1u)] = b;
			usart.rx_head = head + 1u;
		} else {
			usart.rx_overflows++;
		}
	}
	if ((sr & USART_SR_TXE) && (USART2_CR1 & USART_CR1_TXEIE)) {
		uint32_t tail = usart.tx_tail;
		if (tail != usart.tx_head) {
			USART2_DR = usart.tx[tail & (TX_RING - 1u)];
			usart.tx_tail = tail + 1u;
		} else {
			USART2_CR1 &= ~USART_CR1_TXEIE; /* drained */
		}
	}
}

void usart_init(uint32_t baud)
{
	RCC_APB1ENR |= RCC_APB1ENR_USART2EN;
	/* Oversampling by 16: BRR = f_APB1 / baud, rounded (RM0368 19.3.4). */
	USART2_BRR = (BOARD_APB1_HZ + baud / 2u) / baud;
	USART2_CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
	nvic_enable(IRQN_USART2, 8u);
}

bool usart_rx_ready(void)
{
	return usart.rx_tail != usart.rx_head;
}

bool usart_rx_pop(uint8_t *byte)
{
	uint32_t tail = usart.rx_tail;
	if (tail == usart.rx_head)
		return false;
	*byte = usart.rx[tail & (RX_RING - 1u)];
	usart.rx_tail = tail + 1u;
	return true;
}

bool usart_tx_push(const uint8_t *data, size_t len)
{
	uint32_t head = usart.tx_head;
	if (len > TX_RING - (head - usart.tx_tail)) {
		usart.tx_dropped++;
		return false;
	}
	for (size_t i = 0; i < len; i++)
		usart.tx[(head + i) & (TX_RING - 1u)] = data[i];
	usart.tx_head = head + (uint32_t)len;
	uint32_t primask = irq_save(); /* CR1 is read-modify-written by the ISR too */
	USART2_CR1 |= USART_CR1_TXEIE;
	irq_restore(primask);
	return true;
}

struct usart_stats usart_stats(void)
{
	return (struct usart_stats){.rx_overflows = usart.rx_overflows, .tx_dropped = usart.tx_dropped};
}
