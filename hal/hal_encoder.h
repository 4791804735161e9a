/*
 * hal_encoder.h - the flywheel's quadrature encoder.
 */
#ifndef HAL_ENCODER_H
#define HAL_ENCODER_H

#include <stdbool.h>
#include <stdint.h>

#include "hal_types.h"

typedef struct hal_encoder_sample {
    int32_t count;         /* accumulated counts (4 per line), wraps modulo 2^32 */
    uint32_t timestamp_us; /* hal_clock_us() when the count was latched */
} hal_encoder_sample;

/* Latch the current count. Returns HAL_OK, or HAL_EIO when the port detects an
 * encoder fault (e.g. a lost signal); *out is then unchanged. ISR-safe. */
hal_status hal_encoder_read(hal_encoder_sample *out);

#endif /* HAL_ENCODER_H */
