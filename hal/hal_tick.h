/*
 * hal_tick.h - the periodic control tick.
 *
 * The port calls fw_isr_tick() (implemented by firmware/app) at the rate given to
 * hal_tick_start(), from its timer interrupt or, on the host, from the simulation loop.
 */
#ifndef HAL_TICK_H
#define HAL_TICK_H

#include <stdbool.h>
#include <stdint.h>

#include "hal_types.h"

/* Start calling fw_isr_tick() every 1/hz seconds. hz in [1, 10000].
 * Returns HAL_OK, or HAL_EINVAL for hz out of range. Thread only, once. */
hal_status hal_tick_start(uint32_t hz);

/* True if the next tick is already pending, i.e. the current tick handler has run
 * longer than one period. Called at the end of fw_isr_tick() for overrun detection.
 * ISR-safe. */
bool hal_tick_pending(void);

/* Implemented by the application: the tick handler. Called by the port only. */
void fw_isr_tick(void);

#endif /* HAL_TICK_H */
