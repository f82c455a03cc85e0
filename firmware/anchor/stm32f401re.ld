/* STM32F401RE: 512 KB flash at 0x08000000, 96 KB SRAM at 0x20000000 (RM0368 2.3, 2.4). */
ENTRY(Reset_Handler)

STACK_SIZE = 2048;

MEMORY
{
	FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 512K
	RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
}

SECTIONS
{
	.isr_vector : {
		KEEP(*(.isr_vector))
	} > FLASH

	.text : {
		*(.text .text.*)
		*(.rodata .rodata.*)
		. = ALIGN(4);
	} > FLASH

	.ARM.exidx : {
		*(.ARM.exidx* .gnu.linkonce.armexidx.*)
	} > FLASH

	/* The stack comes first in RAM: an overflow runs off the bottom of SRAM into a bus fault
	 * instead of silently into .data. NOLOAD, so `size` counts it with .bss. */
	.stack (NOLOAD) : {
		. = ALIGN(8);
		. = . + STACK_SIZE;
		. = ALIGN(8);
		_estack = .;
	} > RAM

	_sidata = LOADADDR(.data);

	.data : {
		. = ALIGN(4);
		_sdata = .;
		*(.data .data.*)
		. = ALIGN(4);
		_edata = .;
	} > RAM AT > FLASH

	.bss (NOLOAD) : {
		. = ALIGN(4);
		_sbss = .;
		*(.bss .bss.* COMMON)
		. = ALIGN(4);
		_ebss = .;
	} > RAM

}
