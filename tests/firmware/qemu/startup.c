/* Vector table and reset handler for the QEMU test runners: turn the FPU on (the code is built
 * for the hard-float ABI and newlib's start-up may already use it), then hand over to newlib's
 * rdimon crt0 (_start), which zeroes .bss, sets up semihosting and calls main(). */
#include <stdint.h>

extern uint32_t __stack;
void _start(void);
void Reset_Handler(void);
void Fault_Handler(void);

struct vectors {
	uint32_t *sp;
	void (*handler[15])(void);
};

__attribute__((section(".isr_vector"), used)) const struct vectors vectors = {
	.sp = &__stack,
	.handler = {Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
		    Fault_Handler},
};

void Reset_Handler(void)
{
	*(volatile uint32_t *)0xE000ED88u |= 0xFu << 20; /* CPACR: CP10, CP11 full access */
	__asm volatile("dsb\n\tisb" ::: "memory");
	_start();
}

/* A fault: report it through semihosting SYS_EXIT with a failure code, so the test sees it. */
void Fault_Handler(void)
{
	/* r0 = SYS_EXIT (0x18), r1 = ADP_Stopped_InternalError (0x20024) */
	__asm volatile("movs r0, #0x18\n\tldr r1, =0x20024\n\tbkpt 0xAB" ::: "r0", "r1", "memory");
	for (;;)
		;
}
