/*
 * stm32_qemu.h - helpers for images that run under qemu-system-arm: semihosting output
 * and exit, and the virtual-time calibration the benches and FIL images use.
 */
#ifndef STM32_QEMU_H
#define STM32_QEMU_H

#include <stdbool.h>
#include <stdint.h>

/* Semihosting (ARM "Angel" SYS_WRITE0 and SYS_EXIT through BKPT 0xAB). */
void stm32_sh_puts(const char *s);
void stm32_sh_put_kv(const char *key, uint32_t value); /* "key value\n", value in decimal */
void stm32_sh_put_hex(uint32_t value);                 /* 8 hex digits, no newline */
__attribute__((noreturn)) void stm32_sh_exit(bool ok);

/* Run a loop of exactly 10 * n + 2 instructions (8 NOPs, SUBS, BNE per pass; MOV, final
 * fall-through) while SysTick counts freely from its 24-bit reload; returns the SysTick
 * ticks it took. With -icount shift=0 an instruction is 1 ns of virtual time. */
uint32_t stm32_qemu_nop_loop_ticks(uint32_t n);

/* SysTick clock in Hz measured with that loop (rounded to 1 kHz). */
uint32_t stm32_qemu_systick_hz(void);

#endif /* STM32_QEMU_H */
