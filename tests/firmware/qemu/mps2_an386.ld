/* QEMU's mps2-an386 (Cortex-M4F): 4 MB of SSRAM at 0 for code, 4 MB at 0x20000000 for data.
 * QEMU loads every ELF segment at its load address, so .data goes straight to RAM (no copy from
 * flash) and newlib's rdimon start-up only has to zero .bss. */
ENTRY(Reset_Handler)

MEMORY
{
	CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
	RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

SECTIONS
{
	.isr_vector : { KEEP(*(.isr_vector)) } > CODE
	.text : {
		*(.text .text.*)
		KEEP(*(.init))
		KEEP(*(.fini))
		*(.rodata .rodata.*)
		. = ALIGN(4);
		__preinit_array_start = .;
		KEEP(*(.preinit_array))
		__preinit_array_end = .;
		__init_array_start = .;
		KEEP(*(SORT(.init_array.*)))
		KEEP(*(.init_array))
		__init_array_end = .;
		__fini_array_start = .;
		KEEP(*(SORT(.fini_array.*)))
		KEEP(*(.fini_array))
		__fini_array_end = .;
	} > CODE
	.ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

	.data : { *(.data .data.*) } > RAM
	.bss : {
		__bss_start__ = .;
		*(.bss .bss.* COMMON)
		. = ALIGN(8);
		__bss_end__ = .;
	} > RAM
	end = .;
	__end__ = .;
	__stack = ORIGIN(RAM) + LENGTH(RAM);
	__StackTop = __stack;
}
