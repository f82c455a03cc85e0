/* Pin wiring of board.h, and the DW1000 interrupt line. */
#include "board.h"

#include "clock.h"
#include "gpio.h"
#include "spi.h"
#include "stm32f401.h"
#include "usart.h"

static volatile bool board_dw_irq_flag;

void EXTI9_5_IRQHandler(void);
void EXTI9_5_IRQHandler(void)
{
	/* Only note it: the SPI traffic the event needs runs in the main loop, never here. */
	if (gpio_exti_clear(BOARD_DW_IRQ_PIN))
		board_dw_irq_flag = true;
}

void board_init(void)
{
	clock_init();
	RCC_AHB1ENR |= RCC_AHB1ENR_GPIOAEN | RCC_AHB1ENR_GPIOBEN | RCC_AHB1ENR_GPIOCEN;
	RCC_APB2ENR |= RCC_APB2ENR_SYSCFGEN;

	const struct gpio_pin_config spi_pin = {.mode = GPIO_MODE_AF, .fast = true, .af = 5u};
	gpio_configure(GPIO_PORT_A, 5u, &spi_pin);
	gpio_configure(GPIO_PORT_A, 6u, &spi_pin);
	gpio_configure(GPIO_PORT_A, 7u, &spi_pin);
	gpio_write(BOARD_DW_CS_PORT, BOARD_DW_CS_PIN, true);
	const struct gpio_pin_config cs = {.mode = GPIO_MODE_OUTPUT, .fast = true};
	gpio_configure(BOARD_DW_CS_PORT, BOARD_DW_CS_PIN, &cs);
	/* RSTn: open drain with the output latch high = released. */
	gpio_write(BOARD_DW_RST_PORT, BOARD_DW_RST_PIN, true);
	const struct gpio_pin_config rst = {.mode = GPIO_MODE_OUTPUT, .open_drain = true};
	gpio_configure(BOARD_DW_RST_PORT, BOARD_DW_RST_PIN, &rst);
	/* IRQ: a pull-down keeps a missing module from looking like a pending interrupt. */
	const struct gpio_pin_config irq = {.mode = GPIO_MODE_INPUT, .pull = GPIO_PULL_DOWN};
	gpio_configure(BOARD_DW_IRQ_PORT, BOARD_DW_IRQ_PIN, &irq);
	const struct gpio_pin_config dip = {.mode = GPIO_MODE_INPUT, .pull = GPIO_PULL_UP};
	for (uint32_t i = 0; i < 4u; i++)
		gpio_configure(BOARD_DIP_PORT, BOARD_DIP_FIRST_PIN + i, &dip);
	const struct gpio_pin_config uart = {.mode = GPIO_MODE_AF, .pull = GPIO_PULL_UP, .af = 7u};
	gpio_configure(GPIO_PORT_A, 2u, &uart);
	gpio_configure(GPIO_PORT_A, 3u, &uart);

	spi_init();
	usart_init(BOARD_SERIAL_BAUD);
	gpio_exti_rising(BOARD_DW_IRQ_PORT, BOARD_DW_IRQ_PIN);
	/* Above USART2 (8): a DW1000 event is time-critical, a serial byte is not. */
	nvic_enable(IRQN_EXTI9_5, 4u);
}

uint8_t board_dip_address(void)
{
	/* Give the pull-ups time to charge the switch wiring after power-up. */
	clock_delay_us(100u);
	uint32_t idr = GPIO_IDR(BOARD_DIP_PORT) >> BOARD_DIP_FIRST_PIN;
	return (uint8_t)(~idr & 0xFu);
}

bool board_dw_irq_level(void)
{
	return gpio_read(BOARD_DW_IRQ_PORT, BOARD_DW_IRQ_PIN);
}

bool board_dw_irq_take(void)
{
	uint32_t primask = irq_save();
	bool f = board_dw_irq_flag;
	board_dw_irq_flag = false;
	irq_restore(primask);
	return f;
}

void board_dw_reset_pulse(void)
{
	/* The DW1000 needs RSTn low for at least 10 ns; 10 us is plenty and still short. */
	gpio_write(BOARD_DW_RST_PORT, BOARD_DW_RST_PIN, false);
	clock_delay_us(10u);
	gpio_write(BOARD_DW_RST_PORT, BOARD_DW_RST_PIN, true);
}
