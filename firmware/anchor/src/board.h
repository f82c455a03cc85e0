/* NUCLEO-F401RE carrying a DWM1000 on its Arduino header (the pin-out of Arduino DWM1000
 * shields), plus a 4-way DIP switch for the anchor address (seed 3.1):
 *
 *   DWM1000 SPICLK  <- PA5  D13  SPI1_SCK  (AF5)   also drives the Nucleo's LD2: it flickers
 *   DWM1000 SPIMISO -> PA6  D12  SPI1_MISO (AF5)
 *   DWM1000 SPIMOSI <- PA7  D11  SPI1_MOSI (AF5)
 *   DWM1000 SPICSn  <- PB6  D10  GPIO push-pull, idle high
 *   DWM1000 IRQ     -> PA9  D8   EXTI9, rising edge (IRQ active high, SYS_CFG HIRQ_POL)
 *   DWM1000 RSTn    <- PA8  D7   GPIO open-drain: pulled low to reset, else released (the
 *                                DW1000 must never see it driven high)
 *   DIP switch 1..4 -> PC0..PC3  inputs with pull-ups, switch ON = closed to GND = bit set
 *   host link       <> PA2/PA3  USART2 TX/RX (AF7), the ST-LINK's virtual COM port
 *
 * Anchor id = the switches' value (0..15; the Crazyflie numbers anchors from 0); `make ADDR=n`
 * sets any id 0..255 instead. */
#ifndef ANCHOR_BOARD_H
#define ANCHOR_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "stm32f401.h"

#define BOARD_HCLK_HZ 84000000u
#define BOARD_APB1_HZ 42000000u
#define BOARD_APB2_HZ 84000000u

#define BOARD_DW_CS_PORT GPIO_PORT_B
#define BOARD_DW_CS_PIN 6u
#define BOARD_DW_IRQ_PORT GPIO_PORT_A
#define BOARD_DW_IRQ_PIN 9u
#define BOARD_DW_RST_PORT GPIO_PORT_A
#define BOARD_DW_RST_PIN 8u
#define BOARD_DIP_PORT GPIO_PORT_C
#define BOARD_DIP_FIRST_PIN 0u
#define BOARD_SERIAL_BAUD 115200u

/* Clocks, SysTick, pins, SPI1, USART2 and the DW1000 interrupt: everything main() needs. */
void board_init(void);
/* The DIP switches' value (0..15): the anchor id. */
uint8_t board_dip_address(void);
bool board_dw_irq_level(void);
/* Set by the EXTI9 interrupt, cleared by the caller; the level is checked too, because one
 * edge can announce several DW1000 events. */
bool board_dw_irq_take(void);
void board_dw_reset_pulse(void);

#endif
