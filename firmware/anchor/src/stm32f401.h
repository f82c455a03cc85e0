/* The few STM32F401RE and Cortex-M4 registers this firmware touches, written out by hand
 * instead of pulling in a vendor CMSIS/HAL. Addresses and bits are from ST's RM0368 (reference
 * manual of the STM32F401xB/C and xD/E) and PM0214 (Cortex-M4 programming manual); the section
 * of each block is given where it is defined. */
#ifndef ANCHOR_STM32F401_H
#define ANCHOR_STM32F401_H

#include <stdint.h>

#define REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* --- Memory map (RM0368 2.3) */
#define PERIPH_APB1 0x40000000u
#define PERIPH_APB2 0x40010000u
#define PERIPH_AHB1 0x40020000u

/* --- Flash interface (RM0368 3.8): wait states for 84 MHz at 2.7-3.6 V = 2 */
#define FLASH_ACR REG32(0x40023C00u)
#define FLASH_ACR_LATENCY_2WS 2u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)

/* --- PWR (RM0368 5.4.1): VOS = 10, scale 2, allows HCLK up to 84 MHz (also the reset value) */
#define PWR_CR REG32(0x40007000u)
#define PWR_CR_VOS_MASK (3u << 14)
#define PWR_CR_VOS_SCALE2 (2u << 14)

/* --- RCC (RM0368 6.3) */
#define RCC_BASE 0x40023800u
#define RCC_CR REG32(RCC_BASE + 0x00u)
#define RCC_PLLCFGR REG32(RCC_BASE + 0x04u)
#define RCC_CFGR REG32(RCC_BASE + 0x08u)
#define RCC_AHB1ENR REG32(RCC_BASE + 0x30u)
#define RCC_APB1ENR REG32(RCC_BASE + 0x40u)
#define RCC_APB2ENR REG32(RCC_BASE + 0x44u)
#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_PLLCFGR_M_SHIFT 0u  /* PLLM 5:0, VCO input = source / M (1..2 MHz) */
#define RCC_PLLCFGR_N_SHIFT 6u  /* PLLN 14:6, VCO = input * N (192..432 MHz) */
#define RCC_PLLCFGR_P_SHIFT 16u /* PLLP 17:16: 00 = /2, 01 = /4, 10 = /6, 11 = /8 */
#define RCC_PLLCFGR_SRC_HSE (1u << 22)
#define RCC_PLLCFGR_Q_SHIFT 24u /* PLLQ 27:24, USB/SDIO clock = VCO / Q */
#define RCC_CFGR_SW_MASK 3u
#define RCC_CFGR_SW_PLL 2u
#define RCC_CFGR_SWS_MASK (3u << 2)
#define RCC_CFGR_SWS_PLL (2u << 2)
#define RCC_CFGR_PPRE1_DIV2 (4u << 10) /* APB1 at most 42 MHz */
#define RCC_AHB1ENR_GPIOAEN (1u << 0)
#define RCC_AHB1ENR_GPIOBEN (1u << 1)
#define RCC_AHB1ENR_GPIOCEN (1u << 2)
#define RCC_APB1ENR_USART2EN (1u << 17)
#define RCC_APB1ENR_PWREN (1u << 28)
#define RCC_APB2ENR_SPI1EN (1u << 12)
#define RCC_APB2ENR_SYSCFGEN (1u << 14)

/* --- GPIO (RM0368 8.4); port n at 0x40020000 + 0x400 * n */
#define GPIO_BASE(port) (PERIPH_AHB1 + 0x400u * (uint32_t)(port))
#define GPIO_MODER(port) REG32(GPIO_BASE(port) + 0x00u)
#define GPIO_OTYPER(port) REG32(GPIO_BASE(port) + 0x04u)
#define GPIO_OSPEEDR(port) REG32(GPIO_BASE(port) + 0x08u)
#define GPIO_PUPDR(port) REG32(GPIO_BASE(port) + 0x0Cu)
#define GPIO_IDR(port) REG32(GPIO_BASE(port) + 0x10u)
#define GPIO_ODR(port) REG32(GPIO_BASE(port) + 0x14u)
#define GPIO_BSRR(port) REG32(GPIO_BASE(port) + 0x18u)
#define GPIO_AFR(port, pin) REG32(GPIO_BASE(port) + 0x20u + 4u * ((uint32_t)(pin) >> 3))
#define GPIO_PORT_A 0u
#define GPIO_PORT_B 1u
#define GPIO_PORT_C 2u

/* --- SYSCFG (RM0368 7.2.3-7.2.6): EXTICR1..4 pick the port of EXTI line n */
#define SYSCFG_EXTICR(line) REG32(0x40013800u + 0x08u + 4u * ((uint32_t)(line) >> 2))

/* --- EXTI (RM0368 10.3, EXTI registers) */
#define EXTI_IMR REG32(0x40013C00u)
#define EXTI_RTSR REG32(0x40013C08u)
#define EXTI_FTSR REG32(0x40013C0Cu)
#define EXTI_PR REG32(0x40013C14u)

/* --- SPI1 (RM0368 20.5), on APB2 */
#define SPI1_BASE 0x40013000u
#define SPI1_CR1 REG32(SPI1_BASE + 0x00u)
#define SPI1_SR REG32(SPI1_BASE + 0x08u)
#define SPI1_DR REG32(SPI1_BASE + 0x0Cu)
#define SPI_CR1_MSTR (1u << 2)
#define SPI_CR1_BR_SHIFT 3u /* f_PCLK / 2^(BR+1) */
#define SPI_CR1_SPE (1u << 6)
#define SPI_CR1_SSI (1u << 8)
#define SPI_CR1_SSM (1u << 9)
#define SPI_SR_RXNE (1u << 0)
#define SPI_SR_TXE (1u << 1)
#define SPI_SR_BSY (1u << 7)

/* --- USART2 (RM0368 19.6), on APB1 */
#define USART2_BASE 0x40004400u
#define USART2_SR REG32(USART2_BASE + 0x00u)
#define USART2_DR REG32(USART2_BASE + 0x04u)
#define USART2_BRR REG32(USART2_BASE + 0x08u)
#define USART2_CR1 REG32(USART2_BASE + 0x0Cu)
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR1_UE (1u << 13)

/* --- Interrupt numbers (RM0368 10.1, vector table) */
#define IRQN_EXTI9_5 23u
#define IRQN_USART2 38u
#define IRQ_COUNT 85u /* the F401's vector table has 85 peripheral entries (up to SPI4) */

/* --- Cortex-M4 system control (PM0214 4.3 NVIC, 4.4 SCB, 4.5 SysTick, 4.6 FPU) */
#define NVIC_ISER(n) REG32(0xE000E100u + 4u * (uint32_t)(n))
#define NVIC_IPR8(irq) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (uint32_t)(irq)))
#define SCB_ICSR REG32(0xE000ED04u)
#define SCB_ICSR_PENDSTSET (1u << 26)
#define SCB_CPACR REG32(0xE000ED88u)
#define SCB_CPACR_CP10_CP11_FULL (0xFu << 20)
#define SYST_CSR REG32(0xE000E010u)
#define SYST_RVR REG32(0xE000E014u)
#define SYST_CVR REG32(0xE000E018u)
#define SYST_CSR_ENABLE (1u << 0)
#define SYST_CSR_TICKINT (1u << 1)
#define SYST_CSR_CLKSOURCE (1u << 2) /* processor clock */

static inline void nvic_enable(uint32_t irq, uint8_t priority)
{
	/* The F401 implements the top 4 priority bits (PM0214 4.3.7). */
	NVIC_IPR8(irq) = (uint8_t)(priority << 4);
	NVIC_ISER(irq >> 5) = 1u << (irq & 31u);
}

static inline uint32_t irq_save(void)
{
	uint32_t primask;
	__asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
	return primask;
}

static inline void irq_restore(uint32_t primask)
{
	__asm volatile("msr primask, %0" ::"r"(primask) : "memory");
}

static inline void cpu_wait_for_interrupt(void)
{
	__asm volatile("wfi");
}

#endif
