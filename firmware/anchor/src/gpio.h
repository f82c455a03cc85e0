/* GPIO pins and EXTI lines (RM0368 8, 10). */
#ifndef ANCHOR_GPIO_H
#define ANCHOR_GPIO_H

#include <stdbool.h>
#include <stdint.h>

enum gpio_mode { GPIO_MODE_INPUT = 0, GPIO_MODE_OUTPUT = 1, GPIO_MODE_AF = 2, GPIO_MODE_ANALOG = 3 };
enum gpio_pull { GPIO_PULL_NONE = 0, GPIO_PULL_UP = 1, GPIO_PULL_DOWN = 2 };

struct gpio_pin_config {
	enum gpio_mode mode;
	enum gpio_pull pull;
	bool open_drain;
	bool fast;      /* OSPEEDR "high speed": for SPI clock and data */
	uint8_t af;     /* alternate function number, for GPIO_MODE_AF */
};

/* The port's clock must be on (RCC_AHB1ENR). */
void gpio_configure(uint32_t port, uint32_t pin, const struct gpio_pin_config *cfg);
void gpio_write(uint32_t port, uint32_t pin, bool high);
bool gpio_read(uint32_t port, uint32_t pin);
/* Route EXTI line `pin` to `port`, interrupt on rising edges (SYSCFG clock must be on). */
void gpio_exti_rising(uint32_t port, uint32_t pin);
/* Acknowledge a pending EXTI line; returns whether it was pending. */
bool gpio_exti_clear(uint32_t pin);

#endif
