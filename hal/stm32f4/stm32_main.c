/*
 * stm32_main.c - the flashable image's main(): clocks, peripherals, application, tick.
 */
#include "fw_app.h"
#include "hal_motor.h"
#include "hal_tick.h"
#include "stm32_port.h"

#ifndef STM32_DEVICE_NUMBER
#define STM32_DEVICE_NUMBER 0
#endif

int main(void) {
    stm32_clock_init();
    stm32_motor_init(); /* bridge off before anything else can run */
    stm32_encoder_init();
    stm32_battery_init();
    static const fw_app_config cfg = {.device_number = STM32_DEVICE_NUMBER};
    if (fw_app_init(&cfg) != HAL_OK) {
        /* No CAN or bad config: never drive. The watchdog (if started) resets and retries. */
        hal_motor_disable();
        for (;;) {
            __asm__ volatile("wfi");
        }
    }
    (void)hal_tick_start(FW_TICK_HZ);
    for (;;) {
        __asm__ volatile("wfi");
    }
}
