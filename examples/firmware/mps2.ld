/* mps2.ld: memory map of the ARM MPS2 FPGA images AN385 (Cortex-M3) and AN386 (Cortex-M4):
 * 4 MiB ZBT SSRAM1 at 0x00000000 holds code and constants (the "flash"), 4 MiB SSRAM2/3 at
 * 0x20000000 holds the stack, data and bss.  Written for this demo. */
ENTRY(fw_reset)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 0x10000; /* 64 KiB */

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    /* the stack first: an overflow runs off the bottom of RAM instead of into .data/.bss */
    .stack (NOLOAD) : ALIGN(8)
    {
        __stack_limit = .;
        . += STACK_SIZE;
        __stack_top = .;
    } > RAM

    .data : ALIGN(4)
    {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4)
    {
        __bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        __bss_end = .;
    } > RAM

}
