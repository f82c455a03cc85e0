/* Reset and exception entry for the STM32F401 (Cortex-M4F): the vector table, the reset handler
 * that turns the FPU on, copies .data from flash and zeroes .bss, then runs main(). No C library
 * start-up runs: nothing here needs it. */
#include <stdint.h>

#include "stm32f401.h"

/* From the linker script. */
extern uint32_t _estack;
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss;

int main(void);
void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void);
void EXTI9_5_IRQHandler(void);
void USART2_IRQHandler(void);

/* The initial stack pointer, then exception handlers 1..15, then the F401's IRQs (PM0214 2.3.4,
 * RM0368 10.1). A struct, because ISO C has no pointer that is both data and function. Only the
 * IRQs this firmware enables have entries; the NVIC never vectors through the others. */
struct vector_table {
	uint32_t *initial_sp;
	void (*exception[15])(void);
	void (*irq[IRQ_COUNT])(void);
};

__attribute__((section(".isr_vector"), used)) const struct vector_table vector_table = {
	.initial_sp = &_estack,
	.exception = {
		Reset_Handler,   /* 1 reset */
		Default_Handler, /* 2 NMI */
		Default_Handler, /* 3 hard fault */
		Default_Handler, /* 4 memory management fault */
		Default_Handler, /* 5 bus fault */
		Default_Handler, /* 6 usage fault */
		0, 0, 0, 0,      /* 7-10 reserved */
		Default_Handler, /* 11 SVCall */
		Default_Handler, /* 12 debug monitor */
		0,               /* 13 reserved */
		Default_Handler, /* 14 PendSV */
		SysTick_Handler, /* 15 SysTick */
	},
	.irq = {
		[IRQN_EXTI9_5] = EXTI9_5_IRQHandler,
		[IRQN_USART2] = USART2_IRQHandler,
	},
};

void Reset_Handler(void)
{
	/* FPU first (PM0214 4.6.6): with -mfloat-abi=hard any later code may use it. */
	SCB_CPACR |= SCB_CPACR_CP10_CP11_FULL;
	__asm volatile("dsb\n\tisb" ::: "memory");

	for (uint32_t *src = &_sidata, *dst = &_sdata; dst < &_edata;)
		*dst++ = *src++;
	for (uint32_t *dst = &_sbss; dst < &_ebss;)
		*dst++ = 0u;

	(void)main();
	for (;;)
		;
}

/* A fault or an unexpected interrupt: stop here, where a debugger shows it. */
void Default_Handler(void)
{
	for (;;)
		;
}
