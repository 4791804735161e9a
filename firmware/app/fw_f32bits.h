/*
 * fw_f32bits.h - IEEE-754 binary32 bit patterns <-> fixed-point raw values, with integer
 * arithmetic only, so the fixed-point build reads and writes the protocol's float32 fields
 * without soft-float on an FPU-less core. ISR-safe, pure.
 *
 * A fixed raw value with `frac` fractional bits means raw * 2^-frac.
 */
#ifndef FW_F32BITS_H
#define FW_F32BITS_H

#include <stdint.h>

typedef enum fw_f32_class {
    FW_F32_OK = 0,        /* finite and representable: *raw is exact up to rounding */
    FW_F32_SATURATED = 1, /* finite but beyond int32: *raw is INT32_MAX or INT32_MIN */
    FW_F32_NAN = 2,       /* not a number: *raw = 0 */
    FW_F32_INF = 3,       /* +-infinity: *raw = 0 */
} fw_f32_class;

/* raw = round_half_away_from_zero(value * 2^frac), saturated to int32. frac in [0, 31]
 * (larger is treated as 31). -0 and subnormals give 0 (or +-1 when they round up: they
 * cannot for frac <= 31). */
fw_f32_class fw_f32bits_to_q(uint32_t bits, uint8_t frac, int32_t *raw);

/* The float nearest to raw * 2^-frac (ties to even, as C's int -> float conversion),
 * as its bit pattern. frac in [0, 31] (larger is treated as 31). 0 gives +0. */
uint32_t fw_q_to_f32bits(int32_t raw, uint8_t frac);

/* round_half_away_from_zero(raw * mul / 2^frac), saturated to int16; used for the
 * protocol's scaled integer fields (mul = 10 for 0.1 units, 1000 for milli-units).
 * frac in [0, 62], |mul| <= 2^20. */
int16_t fw_q_scale_i16(int32_t raw, uint8_t frac, int32_t mul);

#endif /* FW_F32BITS_H */
