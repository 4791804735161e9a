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
 * int64, output [INT32_MIN, INT32_MAX]; values outside go to the nearest end. */
static inline int32_t fw_q_sat32(int64_t v) {
    if (v > INT32_MAX) {
        return INT32_MAX;
    }
    if (v < INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)v;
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
 * Apply a coefficient: round_half_away(c.mul * x / 2^c.shift), kept in int64.
 * Scaling and overflow: |c.mul| <= 2^31 and |x| <= 2^31, so |c.mul * x| <= 2^62 fits
 * int64 exactly, and so does the result (|result| <= 2^62, = 2^62 only for
 * INT32_MIN * INT32_MIN at shift 0). Two results with one |x| < 2^31 add without
 * overflow; otherwise add with fw_q_add64_sat().
 */
static inline int64_t fw_q_mul(fw_qcoef c, int32_t x) {
    const int64_t p = (int64_t)c.mul * (int64_t)x;
    const unsigned s = c.shift;
    if (s > 62u) {
        return fw_q_rshift_round(p, s); /* never for gaingen's gains: the general path */
    }
    /* 2^(s-1), and 0 for s = 0: the same rounding as fw_q_rshift_round, one branch less */
    const uint64_t half = ((uint64_t)1 << s) >> 1;
    const uint64_t r = (fw_q_mag64(p) + half) >> s; /* <= 2^62 + 2^61: no wrap */
    return p < 0 ? -(int64_t)r : (int64_t)r;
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

/* a - b saturated to int32. Scaling and overflow: a, b in one format; the difference is
 * exact in int64 (|a - b| < 2^32), then saturated: exact whenever it fits in int32. */
static inline int32_t fw_q_sub_sat(int32_t a, int32_t b) {
    return fw_q_sat32((int64_t)a - (int64_t)b);
}

/* a + b saturated to int32. Scaling and overflow: as fw_q_sub_sat. */
static inline int32_t fw_q_add_sat(int32_t a, int32_t b) {
    return fw_q_sat32((int64_t)a + (int64_t)b);
}

/* Clamp v to [-lim, lim]. Scaling and overflow: v any int64 in lim's format; lim < 0 is
 * taken as 0; the result fits int32 because |lim| <= INT32_MAX (never INT32_MIN). */
static inline int32_t fw_q_clamp_sym(int64_t v, int32_t lim) {
    const int64_t l = lim < 0 ? 0 : (int64_t)lim;
    if (v > l) {
        return (int32_t)l;
    }
    if (v < -l) {
        return (int32_t)(-l);
    }
    return (int32_t)v;
}

#endif /* FW_Q_H */
