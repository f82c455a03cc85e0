/* RCC and SysTick. The HSI RC oscillator feeds the PLL, so the firmware does not depend on how
 * a Nucleo's HSE solder bridges are set; its 1 % accuracy does not matter here, as every UWB
 * time is the DW1000's own crystal:
 *   VCO in = 16 MHz / M(16) = 1 MHz, VCO = 1 MHz * N(336) = 336 MHz,
 *   SYSCLK = VCO / P(4) = 84 MHz, 48 MHz domain = VCO / Q(7) = 48 MHz (unused).
 * AHB 84 MHz, APB1 42 MHz (its maximum), APB2 84 MHz. */
#include "clock.h"

#include "board.h"
#include "stm32f401.h"

#define SYSTICK_HZ (1000000u / CLOCK_TICK_US)
#define SYSTICK_RELOAD (BOARD_HCLK_HZ / SYSTICK_HZ - 1u)
#define CYCLES_PER_US (BOARD_HCLK_HZ / 1000000u)

static volatile uint64_t clock_ms;

void SysTick_Handler(void);
void SysTick_Handler(void)
{
	clock_ms++;
}

void clock_init(void)
{
	RCC_CR |= RCC_CR_HSION;
	while (!(RCC_CR & RCC_CR_HSIRDY))
		;
	RCC_APB1ENR |= RCC_APB1ENR_PWREN;
	PWR_CR = (PWR_CR & ~PWR_CR_VOS_MASK) | PWR_CR_VOS_SCALE2;
	/* Wait states before the clock goes up, never after. */
	FLASH_ACR = FLASH_ACR_LATENCY_2WS | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;

	RCC_PLLCFGR = (16u << RCC_PLLCFGR_M_SHIFT) | (336u << RCC_PLLCFGR_N_SHIFT) |
		      (1u << RCC_PLLCFGR_P_SHIFT) | (7u << RCC_PLLCFGR_Q_SHIFT); /* SRC = HSI */
	RCC_CR |= RCC_CR_PLLON;
	while (!(RCC_CR & RCC_CR_PLLRDY))
		;
	RCC_CFGR = RCC_CFGR_PPRE1_DIV2 | RCC_CFGR_SW_PLL;
	while ((RCC_CFGR & RCC_CFGR_SWS_MASK) != RCC_CFGR_SWS_PLL)
		;

	SYST_RVR = SYSTICK_RELOAD;
	SYST_CVR = 0u;
	SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_TICKINT | SYST_CSR_ENABLE;
}

uint64_t clock_now_us(void)
{
	uint32_t primask = irq_save();
	uint64_t ms = clock_ms;
	uint32_t val = SYST_CVR;
	/* The counter wrapped but its interrupt has not run yet: count that millisecond, and
	 * re-read the counter, which is now surely past the wrap. */
	if (SCB_ICSR & SCB_ICSR_PENDSTSET) {
		ms++;
		val = SYST_CVR;
	}
	irq_restore(primask);
	return ms * 1000u + (SYSTICK_RELOAD - val) / CYCLES_PER_US;
}

void clock_delay_us(uint32_t us)
{
	uint64_t end = clock_now_us() + us;
	while (clock_now_us() < end)
		;
}
