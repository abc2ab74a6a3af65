/* Memory map of the Arm MPS2 AN500 (Cortex-M7) board as QEMU models it:
   4 MiB ZBT SSRAM1 at 0x00000000 used as code memory, 4 MiB SSRAM2/3 at 0x20000000 as RAM.
   A production target (e.g. STM32H7) gets its own script; the sections stay the same. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(reset_handler)
/* The timing image's run needs 68 KiB of stack, the self-test image's 26 KiB (measured under QEMU
   by painting the stack). The stack sits right above .bss and an overflow runs silently into the
   last objects of .bss, so keep a margin. */
_stack_size = 96K;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH

  .text : {
    *(.text*)
    *(.rodata*)
    . = ALIGN(8);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .init_array : {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data : {
    . = ALIGN(8);
    __data_start = .;
    *(.data*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : {
    . = ALIGN(8);
    __bss_start = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM
  /* Only newlib's sbrk (linked if someone calls malloc) looks at this; the firmware never does. */
  PROVIDE(end = .);

  .stack (NOLOAD) : {
    . = ALIGN(8);
    . = . + _stack_size;
    __stack_top = .;
  } > RAM

  /DISCARD/ : { *(.ARM.attributes) }
}
