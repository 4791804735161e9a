/*
 * fw_angle.c - angle modulus: wrap to [-pi, pi), in float and fixed point.
 *
 * Both reduce exactly: the input is an exact m * 2^e, and frac(m * 2^e / (2 pi)) is
 * taken against a 256-bit 1/(2 pi) (Payne-Hanek), so even a huge float angle (1e30 rad,
 * whose ulp is many turns) gets the true remainder of the value it holds, not the
 * remainder against a rounded 2 pi. Integer arithmetic only: no libm, no double.
 */
#include <string.h>

#include "fw_loop.h"

/* 1/(2 pi) = sum W[i] 2^(-32 (i+1)): 256 fraction bits (ends the table error < 2^-256). */
static const uint32_t fw_inv_2pi_w[8] = {
    0x28be60dbu, 0x9391054au, 0x7f09d5f4u, 0x7d4d3770u,
    0x36d8a566u, 0x4f10e410u, 0x7f9458eau, 0xf7aef158u,
};

#define FW_PI_Q61_FLOOR       0x6487ed5110b4611aull /* floor(pi * 2^61) */
#define FW_TWO_PI_Q61         0xc90fdaa22168c235ull /* round(2 pi * 2^61) */
#define FW_ANGLE_F32_BELOW_PI 3.14159250e+00f       /* largest float < pi */

/* hi:lo = a * b, 64 x 64 -> 128 bits from 32-bit limbs (no __int128 on 32-bit targets). */
static void fw_mul_64x64(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo) {
    const uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
    const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    const uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu); /* < 3*2^32 */
    *lo = (mid << 32) | (p00 & 0xffffffffu);
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

/*
 * Turns of m * 2^e modulo one, as Q0.64 (truncated; error < 2^-120 of a turn).
 * m < 2^32, e in [-200, 104] (float exponents, fixed fractions).
 * Accumulates into a 128-bit fraction acc = value * 2^128 mod 2^128.
 */
static uint64_t fw_turns_q64(uint32_t m, int e) {
    uint64_t acc_hi = 0, acc_lo = 0;
    for (int i = 0; i < 8; i++) {
        const uint64_t p = (uint64_t)m * fw_inv_2pi_w[i]; /* < 2^64 */
        /* term = p * 2^(e - 32 (i+1)) = p * 2^(k - 128) with k = e + 96 - 32 i */
        const int k = e + 96 - 32 * i;
        uint64_t t_hi, t_lo;
        if (k >= 128) {
            continue; /* integer turns only */
        } else if (k >= 64) {
            t_hi = p << (k - 64);
            t_lo = 0;
        } else if (k > 0) {
            t_hi = p >> (64 - k);
            t_lo = p << k;
        } else if (k > -64) {
            t_hi = 0;
            t_lo = p >> (-k);
        } else {
            continue; /* below 2^-128 of a turn */
        }
        acc_lo += t_lo;
        acc_hi += t_hi + (acc_lo < t_lo ? 1u : 0u);
    }
    return acc_hi;
}

/* Signed turns in [-1/2, 1/2) as Q0.64 from [0, 1) turns, negated when neg. */
static int64_t fw_turns_centered(uint64_t turns, int neg) {
    const uint64_t u = neg ? (uint64_t)0 - turns : turns; /* mod 2^64 */
    if (u < ((uint64_t)1 << 63)) {
        return (int64_t)u;
    }
    if (u == ((uint64_t)1 << 63)) {
        return INT64_MIN;
    }
    return -(int64_t)((uint64_t)0 - u);
}

/*
 * Float: |angle| < pi is returned as is (exact). NaN and +-inf give NaN. Otherwise the
 * exact remainder is rounded once to float (error <= 1/2 ulp, <= 1.2e-7 rad) and kept
 * inside [-pi, pi): a result that rounds onto +-float(pi) (|float(pi)| > pi) is reported
 * as +-(largest float below pi), the nearest float inside.
 */
float fw_angle_modulus_f32(float angle) {
    uint32_t bits;
    memcpy(&bits, &angle, sizeof bits);
    const uint32_t biased = (bits >> 23) & 0xffu;
    if (biased == 0xffu) {
        return angle - angle; /* inf - inf and NaN - NaN are NaN */
    }
    if (angle < FW_ANGLE_F32_BELOW_PI && angle > -FW_ANGLE_F32_BELOW_PI) {
        return angle;
    }
    const uint32_t m = (bits & 0x7fffffu) | 0x800000u; /* normal: |angle| >= pi */
    const int e = (int)biased - 150;
    const int64_t t = fw_turns_centered(fw_turns_q64(m, e), (bits >> 31) != 0u);
    /* radians in Q61 from the 128-bit product |t| * 2 pi 2^61 / 2^64, rounded once at
     * 2^-61; then one rounding to float (* 2^-61 is exact): error <= 1/2 ulp + 2^-62 */
    const uint64_t tmag = t < 0 ? (uint64_t)0 - (uint64_t)t : (uint64_t)t; /* <= 2^63 */
    uint64_t hi, lo;
    fw_mul_64x64(tmag, FW_TWO_PI_Q61, &hi, &lo);
    const float mag = (float)(hi + (lo >> 63)) * 0x1p-61f; /* < pi 2^61 + 1: no overflow */
    /* The exact remainder is in [-pi, pi); rounding may push it onto +-float(pi), which
     * is outside. The nearest float inside is then +-FW_ANGLE_F32_BELOW_PI itself. */
    const float out = t < 0 ? -mag : mag;
    if (out > FW_ANGLE_F32_BELOW_PI) {
        return FW_ANGLE_F32_BELOW_PI;
    }
    if (out < -FW_ANGLE_F32_BELOW_PI) {
        return -FW_ANGLE_F32_BELOW_PI;
    }
    return out;
}

/*
 * Fixed point. Scaling and overflow:
 *   in/out: angle raw = rad * 2^frac, int32. Output in [-P, P], P = floor(pi * 2^frac),
 *   the representable part of [-pi, pi). LSB 2^-frac rad.
 *   frac >= 30: every int32 is within +-2 rad, returned unchanged. |angle| <= P: unchanged.
 *   Otherwise the exact remainder (turns in Q0.64, see fw_turns_q64) is scaled by
 *   round(2 pi 2^61) in a 128-bit product and rounded half away from zero on its
 *   magnitude: error <= 1/2 LSB + 2^-30 LSB. A result that rounds to +-(P+1) is reported
 *   as +-P (error < 1 LSB, still the nearest point inside the range). No overflow: |t| <= 2^63,
 *   2 pi 2^61 < 2^64, and the shifted result <= 2^31.
 */
int32_t fw_angle_modulus_q(int32_t angle, uint8_t frac) {
    if (frac >= 30u) {
        return angle;
    }
    const int64_t p = (int64_t)(FW_PI_Q61_FLOOR >> (61u - frac));
    const int64_t a = angle;
    if (a <= p && a >= -p) {
        return angle;
    }
    const uint32_t mag = (uint32_t)(a < 0 ? -a : a); /* <= 2^31 */
    const int64_t t = fw_turns_centered(fw_turns_q64(mag, -(int)frac), a < 0);
    const uint64_t tmag = t < 0 ? (uint64_t)0 - (uint64_t)t : (uint64_t)t; /* <= 2^63 */
    uint64_t hi, lo;
    fw_mul_64x64(tmag, FW_TWO_PI_Q61, &hi, &lo);
    /* value = hi:lo / 2^(125 - frac); 125 - frac in [96, 125] so only hi matters past the
     * rounding bit, which sits at 2^(124 - frac), i.e. bit (60 - frac) of hi. */
    const unsigned sh = 61u - frac; /* shift of hi: 125 - frac - 64, in [32, 61] */
    const uint64_t r = (hi + ((uint64_t)1 << (sh - 1u))) >> sh; /* lo only below 1/2 LSB */
    /* exact value v in [-pi 2^frac, pi 2^frac): if it rounded to +-(P+1), +-P is the
     * nearest representable point of the circle (closer than the other side's -+P) */
    const int64_t out = t < 0 ? -(int64_t)r : (int64_t)r;
    if (out > p) {
        return (int32_t)p;
    }
    if (out < -p) {
        return (int32_t)-p;
    }
    return (int32_t)out;
}
