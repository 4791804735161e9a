/*
 * hal_critical.h - short critical sections (interrupts masked).
 */
#ifndef HAL_CRITICAL_H
#define HAL_CRITICAL_H

#include <stdint.h>

typedef uint32_t hal_irq_state;

/* Mask interrupts and return the previous mask state; nests. ISR-safe. */
hal_irq_state hal_critical_enter(void);

/* Restore the mask state returned by the matching hal_critical_enter(). ISR-safe. */
void hal_critical_exit(hal_irq_state state);

#endif /* HAL_CRITICAL_H */
