/*
 * fw_q.h - saturating, rounding fixed-point primitives used by the _q functions.
 *
 * All arithmetic that could overflow is done in int64_t on operands whose range is
 * stated below, then saturated back to int32_t. Right shifts are only ever applied to
 * unsigned magnitudes, so no implementation-defined shift of a negative value occurs.
 * Rounding is to nearest, ties away from zero. Static inline: usable from an ISR,
 * no globals, no libm.
 */
#ifndef FW_Q_H
#define FW_Q_H

#include <stdint.h>

#include "fw_gains.h"

/* Saturate an int64 to int32. Scaling and overflow: format unchanged (any), input any
 * int64, output [INT32_MIN, INT32_MAX]; values outside go to the nearest end. The range
 * test is one unsigned 64-bit add and a look at the high word (v + 2^31 < 2^32, computed
 * modulo 2^64, holds exactly for v in int32), cheaper on 32-bit cores than two compares. */
static inline int32_t fw_q_sat32(int64_t v) {
    if ((((uint64_t)v + 0x80000000u) >> 32) == 0u) {
        return (int32_t)v;
    }
    return v < 0 ? INT32_MIN : INT32_MAX;
}

/* |v| as uint64_t. Scaling and overflow: defined for every v, INT64_MIN gives 2^63 (the
 * negation is done in uint64, where it cannot overflow). */
static inline uint64_t fw_q_mag64(int64_t v) {
    return v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
}

/*
 * round_half_away(v / 2^shift).
 * Scaling and overflow: v any int64; result magnitude <= 2^(63-shift) + 1.
 * The magnitude is rounded (add 2^(shift-1), shift right) then the sign is put back,
 * so ties go away from zero and -x rounds to exactly -(x rounded). shift 0 returns v.
 * shift >= 64: |v| / 2^64 <= 1/2, so 0, except the single tie v = INT64_MIN at shift 64.
 */
static inline int64_t fw_q_rshift_round(int64_t v, unsigned shift) {
    if (shift == 0u) {
        return v;
    }
    if (shift >= 64u) {
        return (shift == 64u && v == INT64_MIN) ? -1 : 0;
    }
    const uint64_t mag = fw_q_mag64(v); /* <= 2^63 */
    /* <= 2^63 + 2^62 < 2^64: no wrap. Result <= 2^62 + 1/2 rounded: fits int64. */
    const uint64_t r = (mag + ((uint64_t)1 << (shift - 1u))) >> shift;
    return v < 0 ? -(int64_t)r : (int64_t)r;
}

/*
 * fw_q_mul for a shift in [1, 62] (every gaingen coefficient); the caller guarantees it.
 * Scaling and overflow: |c.mul * x| <= 2^62 as in fw_q_mul; |result| <= 2^61 (shift 1),
 * so the sum of three results cannot overflow int64.
 * Rounding: ties away from zero on the magnitude, as fw_q_rshift_round, but without
 * forming 2^(shift-1): floor((m + 2^(s-1)) / 2^s) = (floor(m / 2^(s-1)) + 1) >> 1 (nested
 * floors), which on a 32-bit core saves building a 64-bit constant from a variable shift.
 */
static inline int64_t fw_q_mul_s1(fw_qcoef c, int32_t x) {
    const int64_t p = (int64_t)c.mul * (int64_t)x;
    const uint64_t mag = fw_q_mag64(p);                     /* <= 2^62 */
    const uint64_t r = ((mag >> (c.shift - 1u)) + 1u) >> 1; /* <= 2^61 */
    return p < 0 ? -(int64_t)r : (int64_t)r;
}

/* True when fw_q_mul_s1 applies to c (shift in [1, 62]). */
static inline int fw_q_shift_ok(fw_qcoef c) {
    return (unsigned)c.shift - 1u <= 61u;
}

/*
 * Apply a coefficient: round_half_away(c.mul * x / 2^c.shift), kept in int64.
 * Scaling and overflow: |c.mul| <= 2^31 and |x| <= 2^31, so |c.mul * x| <= 2^62 fits
 * int64 exactly, and so does the result (|result| <= 2^62, = 2^62 only for
 * INT32_MIN * INT32_MIN at shift 0). Two results with one |x| < 2^31 add without
 * overflow; otherwise add with fw_q_add64_sat().
 */
static inline int64_t fw_q_mul(fw_qcoef c, int32_t x) {
    if (fw_q_shift_ok(c)) {
        return fw_q_mul_s1(c, x);
    }
    /* shift 0 or > 62: never for gaingen's gains, the general path */
    return fw_q_rshift_round((int64_t)c.mul * (int64_t)x, c.shift);
}

/* a + b saturated to [INT64_MIN, INT64_MAX]. Used where the true sum can reach 2^63;
 * a saturated partial sum is >= 2^63 - 1 in magnitude, far beyond any int32 result, so
 * a later term (|t| <= 2^62) cannot bring it back across the final int32 saturation. */
static inline int64_t fw_q_add64_sat(int64_t a, int64_t b) {
    if (b > 0 && a > INT64_MAX - b) {
        return INT64_MAX;
    }
    if (b < 0 && a < INT64_MIN - b) {
        return INT64_MIN;
    }
    return a + b;
}

/* a - b saturated to int32. Scaling and overflow: a, b in one format; exact whenever the
 * difference fits in int32. On overflow the true difference has the sign of a (b has the
 * other sign), which picks the end. The overflow flag of one 32-bit subtract replaces an
 * int64 difference and two 64-bit compares. */
static inline int32_t fw_q_sub_sat(int32_t a, int32_t b) {
    int32_t d;
    if (__builtin_sub_overflow(a, b, &d)) {
        return a < 0 ? INT32_MIN : INT32_MAX;
    }
    return d;
}

/* a + b saturated to int32. Scaling and overflow: as fw_q_sub_sat; on overflow a and b
 * have one sign, which the true sum has too. */
static inline int32_t fw_q_add_sat(int32_t a, int32_t b) {
    int32_t d;
    if (__builtin_add_overflow(a, b, &d)) {
        return a < 0 ? INT32_MIN : INT32_MAX;
    }
    return d;
}

/* Clamp v to [-lim, lim]. Scaling and overflow: v any int64 in lim's format; lim < 0 is
 * taken as 0; the result fits int32 because |lim| <= INT32_MAX (never INT32_MIN). */
static inline int32_t fw_q_clamp_sym(int64_t v, int32_t lim) {
    /* saturating to int32 first is monotone and keeps [-lim, lim]: the clamp is 32-bit */
    const int32_t l = lim < 0 ? 0 : lim;
    const int32_t w = fw_q_sat32(v);
    if (w > l) {
        return l;
    }
    if (w < -l) {
        return -l;
    }
    return w;
}

#endif /* FW_Q_H */
