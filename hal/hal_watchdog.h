/*
 * hal_watchdog.h - the independent watchdog: resets the MCU when not kicked in time.
 */
#ifndef HAL_WATCHDOG_H
#define HAL_WATCHDOG_H

#include <stdint.h>

#include "hal_types.h"

/* Start the watchdog with a timeout in [1, 4000] ms. It cannot be stopped.
 * Returns HAL_OK or HAL_EINVAL. Thread only, once. */
hal_status hal_watchdog_start(uint32_t timeout_ms);

/* Restart the watchdog countdown. ISR-safe. */
void hal_watchdog_kick(void);

#endif /* HAL_WATCHDOG_H */
