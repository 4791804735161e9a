/*
 * stm32_critical.c - critical sections by PRIMASK (ARMv7-M ARM B5.2.3 MRS/MSR, CPS).
 */
#include "hal_critical.h"

hal_irq_state hal_critical_enter(void) {
    hal_irq_state primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}

void hal_critical_exit(hal_irq_state state) {
    __asm__ volatile("msr primask, %0" ::"r"(state) : "memory");
}
