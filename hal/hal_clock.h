/*
 * hal_clock.h - a monotonic microsecond clock.
 */
#ifndef HAL_CLOCK_H
#define HAL_CLOCK_H

#include <stdint.h>

/* Microseconds since start, wrapping modulo 2^32 (every 71.6 minutes): compare
 * times only by unsigned difference. ISR-safe. */
uint32_t hal_clock_us(void);

#endif /* HAL_CLOCK_H */
