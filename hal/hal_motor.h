/*
 * hal_motor.h - the H-bridge driving the motor.
 *
 * Duty is a signed Q15 fraction of the battery voltage: -32767 is full reverse,
 * 0 is no drive, +32767 is full forward (LSB 1/32767). Positive duty spins the
 * flywheel in the direction the encoder counts up.
 */
#ifndef HAL_MOTOR_H
#define HAL_MOTOR_H

#include <stdint.h>

#include "hal_types.h"

#define HAL_MOTOR_DUTY_MAX 32767

typedef enum hal_motor_idle {
    HAL_MOTOR_COAST = 0, /* zero duty leaves the bridge open: the flywheel spins down freely */
    HAL_MOTOR_BRAKE = 1, /* zero duty shorts the motor: it brakes */
} hal_motor_idle;

/* Drive with duty in [-32767, 32767] and enable the bridge.
 * Returns HAL_OK, or HAL_EINVAL (duty out of range; output unchanged). ISR-safe. */
hal_status hal_motor_set_duty(int32_t duty_q15);

/* What zero duty does. Returns HAL_OK or HAL_EINVAL. ISR-safe. */
hal_status hal_motor_set_idle(hal_motor_idle mode);

/* Turn every bridge switch off (coast) until the next hal_motor_set_duty(). ISR-safe. */
void hal_motor_disable(void);

#endif /* HAL_MOTOR_H */
