/*
 * stm32_wait.c - bounded polling of a status bit (every wait in the port has a limit).
 */
#include "stm32_port.h"

bool stm32_wait_bits(const volatile uint32_t *reg, uint32_t mask, uint32_t want,
                     uint32_t max_polls) {
    for (uint32_t i = 0; i < max_polls; i++) {
        if ((*reg & mask) == want) {
            return true;
        }
    }
    return (*reg & mask) == want;
}
