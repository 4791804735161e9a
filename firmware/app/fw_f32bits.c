/*
 * fw_f32bits.c - IEEE-754 binary32 <-> fixed point with integers only (see fw_f32bits.h).
 */
#include "fw_f32bits.h"

#define FW_F32_MANT_BITS 23u
#define FW_F32_MANT_MASK 0x007FFFFFu
#define FW_F32_EXP_MAX   0xFFu
#define FW_F32_BIAS      127

static uint8_t fw_clamp_frac(uint8_t frac) {
    return frac > 31u ? 31u : frac;
}

fw_f32_class fw_f32bits_to_q(uint32_t bits, uint8_t frac, int32_t *raw) {
    const uint32_t negative = bits >> 31;
    const uint32_t exp_field = (bits >> FW_F32_MANT_BITS) & FW_F32_EXP_MAX;
    const uint32_t mant_field = bits & FW_F32_MANT_MASK;
    *raw = 0;
    if (exp_field == FW_F32_EXP_MAX) {
        return mant_field != 0u ? FW_F32_NAN : FW_F32_INF;
    }
    if (exp_field == 0u) {
        /* zero or subnormal: below 2^-126, so below 2^-95 after scaling: rounds to 0 */
        return FW_F32_OK;
    }
    /* value = m * 2^(exp_field - 150); raw = m * 2^e */
    const uint64_t m = (uint64_t)(mant_field | (1u << FW_F32_MANT_BITS));
    const int32_t e = (int32_t)exp_field - 150 + (int32_t)fw_clamp_frac(frac);
    uint64_t mag;
    if (e >= 0) {
        if (e > 8) { /* m >= 2^23, so m * 2^9 >= 2^32: beyond int32 either way */
            *raw = negative ? INT32_MIN : INT32_MAX;
            return FW_F32_SATURATED;
        }
        mag = m << (uint32_t)e;
    } else {
        const uint32_t s = (uint32_t)(-e) > 63u ? 63u : (uint32_t)(-e);
        mag = (m + (1ull << (s - 1u))) >> s; /* half away from zero on the magnitude */
    }
    if (negative) {
        if (mag > 0x80000000ull) {
            *raw = INT32_MIN;
            return FW_F32_SATURATED;
        }
        /* mag in [0, 2^31]: -mag fits */
        *raw = (int32_t)(-(int64_t)mag);
    } else {
        if (mag > 0x7FFFFFFFull) {
            *raw = INT32_MAX;
            return FW_F32_SATURATED;
        }
        *raw = (int32_t)mag;
    }
    return FW_F32_OK;
}

uint32_t fw_q_to_f32bits(int32_t raw, uint8_t frac) {
    if (raw == 0) {
        return 0u;
    }
    const uint32_t sign = raw < 0 ? 0x80000000u : 0u;
    /* |raw| without negating INT32_MIN in int32 */
    uint32_t mag = raw < 0 ? 0u - (uint32_t)raw : (uint32_t)raw;
    uint32_t p = 31u; /* position of the top set bit */
    while ((mag & (1u << p)) == 0u) {
        p--;
    }
    uint32_t m;
    if (p > FW_F32_MANT_BITS) {
        const uint32_t shift = p - FW_F32_MANT_BITS;
        const uint32_t rem = mag & ((1u << shift) - 1u);
        const uint32_t half = 1u << (shift - 1u);
        m = mag >> shift;
        if (rem > half || (rem == half && (m & 1u) != 0u)) {
            m++; /* to nearest, ties to even */
        }
        if (m == (1u << (FW_F32_MANT_BITS + 1u))) {
            m >>= 1;
            p++;
        }
    } else {
        m = mag << (FW_F32_MANT_BITS - p);
    }
    /* value in [2^(p - frac), 2^(p - frac + 1)): always a normal float for these ranges */
    const uint32_t exp_field = (uint32_t)((int32_t)p - (int32_t)fw_clamp_frac(frac) + FW_F32_BIAS);
    return sign | (exp_field << FW_F32_MANT_BITS) | (m & FW_F32_MANT_MASK);
}

int16_t fw_q_scale_i16(int32_t raw, uint8_t frac, int32_t mul) {
    const int64_t p = (int64_t)raw * (int64_t)mul; /* |p| <= 2^51 */
    uint64_t mag = p < 0 ? (uint64_t)(-p) : (uint64_t)p;
    const uint32_t f = frac > 62u ? 62u : frac;
    mag = (mag + ((1ull << f) >> 1)) >> f; /* + half: away from zero */
    if (p < 0) {
        return mag >= 32768u ? INT16_MIN : (int16_t)(-(int32_t)mag);
    }
    return mag >= 32767u ? INT16_MAX : (int16_t)mag;
}
