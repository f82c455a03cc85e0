#include "gpio.h"

#include "stm32f401.h"

void gpio_configure(uint32_t port, uint32_t pin, const struct gpio_pin_config *cfg)
{
	uint32_t two = pin * 2u;
	/* Alternate function first, so the pin never shows a wrong peripheral signal. */
	uint32_t afshift = (pin & 7u) * 4u;
	GPIO_AFR(port, pin) = (GPIO_AFR(port, pin) & ~(0xFu << afshift)) | ((uint32_t)cfg->af << afshift);
	GPIO_OTYPER(port) = (GPIO_OTYPER(port) & ~(1u << pin)) | ((cfg->open_drain ? 1u : 0u) << pin);
	GPIO_OSPEEDR(port) = (GPIO_OSPEEDR(port) & ~(3u << two)) | ((cfg->fast ? 2u : 0u) << two);
	GPIO_PUPDR(port) = (GPIO_PUPDR(port) & ~(3u << two)) | ((uint32_t)cfg->pull << two);
	GPIO_MODER(port) = (GPIO_MODER(port) & ~(3u << two)) | ((uint32_t)cfg->mode << two);
}

void gpio_write(uint32_t port, uint32_t pin, bool high)
{
	/* BSRR: set in bits 15:0, reset in 31:16, atomic with respect to interrupts. */
	GPIO_BSRR(port) = high ? (1u << pin) : (1u << (pin + 16u));
}

bool gpio_read(uint32_t port, uint32_t pin)
{
	return (GPIO_IDR(port) >> pin) & 1u;
}

void gpio_exti_rising(uint32_t port, uint32_t pin)
{
	uint32_t shift = (pin & 3u) * 4u;
	SYSCFG_EXTICR(pin) = (SYSCFG_EXTICR(pin) & ~(0xFu << shift)) | (port << shift);
	EXTI_RTSR |= 1u << pin;
	EXTI_FTSR &= ~(1u << pin);
	EXTI_PR = 1u << pin; /* forget an edge seen before the line was set up */
	EXTI_IMR |= 1u << pin;
}

bool gpio_exti_clear(uint32_t pin)
{
	bool pending = (EXTI_PR >> pin) & 1u;
	if (pending)
		EXTI_PR = 1u << pin; /* write 1 to clear */
	return pending;
}
