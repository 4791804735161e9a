/*
 * stm32f4.ld - STM32F405RG / STM32F205RG: 1 MiB flash at 0x08000000, 128 KiB SRAM at
 * 0x20000000 (the F405's extra 64 KiB CCM is not used).
 *
 * The stack sits at the bottom of SRAM, so an overflow runs off the start of SRAM into a
 * bus fault (which cuts the bridge) instead of silently into .data/.bss.
 * No heap: its size is 0 and the image must not reference malloc (checked by a test).
 */
STACK_SIZE = 2048;
HEAP_SIZE = 0;

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

ENTRY(stm32_reset_handler)

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init)) KEEP(*(.fini))
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    _sstack = .;
    . = . + STACK_SIZE;
    . = ALIGN(8);
    _estack = .;
  } > RAM

  .data :
  {
    . = ALIGN(4);
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  _sidata = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM

  .heap (NOLOAD) :
  {
    . = ALIGN(8);
    end = .;
    __heap_start = .;
    . = . + HEAP_SIZE;
    __heap_end = .;
  } > RAM

  /DISCARD/ : { *(.ARM.attributes.discard) }
}
