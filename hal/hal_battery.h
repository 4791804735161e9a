/*
 * hal_battery.h - the supply (battery) voltage.
 */
#ifndef HAL_BATTERY_H
#define HAL_BATTERY_H

#include <stdint.h>

/* Latest battery voltage in millivolts (0 when unknown or the divider is open).
 * Validation is the application's job. ISR-safe, never blocks. */
uint32_t hal_battery_mv(void);

#endif /* HAL_BATTERY_H */
