/* Memory map of the Arm MPS2 AN500 (Cortex-M7) board as QEMU models it:
   4 MiB ZBT SSRAM1 at 0x00000000 used as code memory, 4 MiB SSRAM2/3 at 0x20000000 as RAM.
   A production target (e.g. STM32H7) gets its own script; the sections stay the same. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(reset_handler)
/* The timing image's run needs 58.7 KiB of stack, the self-test image's 25 KiB: startup.cpp
   paints the stack, prints its high-water mark after every run and fails the image above 3/4. */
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

  /* The stack first, at the bottom of RAM: an overflow runs off the start of RAM instead of into
     .bss (a bus fault where nothing is mapped below RAM; QEMU's board takes the writes, tried with
     a 100 KiB frame) and the high-water check of startup.cpp reports the stack full. */
  .stack (NOLOAD) : {
    . = ALIGN(8);
    __stack_bottom = .;
    . = . + _stack_size;
    __stack_top = .;
  } > RAM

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

  /DISCARD/ : { *(.ARM.attributes) }
}
