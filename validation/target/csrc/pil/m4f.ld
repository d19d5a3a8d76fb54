/* m4f.ld: memory map of QEMU's mps2-an386 (Cortex-M4F) for the PIL images.
 * Code and the vector table at 0x0 (4 MB), RAM at 0x20000000 (4 MB).
 * .data is placed in RAM with its load address there too: QEMU's ELF loader
 * writes it in place, so the reset handler copies nothing. Stack at the top
 * of RAM, heap (newlib's printf buffers, harness only) from `end` upwards. */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

__stack_top = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
    .text : {
        *(.text .text.*)
        *(.rodata .rodata.*)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
    } > FLASH
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
    .data : {
        __data_start__ = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end__ = .;
    } > RAM
    .bss (NOLOAD) : {
        __bss_start__ = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > RAM
    end = .;
    _end = .;
    __end__ = .;
    __heap_limit = __stack_top - 0x10000;
}
