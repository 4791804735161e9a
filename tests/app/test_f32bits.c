/*
 * test_f32bits.c - the integer-only float32 <-> fixed conversions (fw_f32bits.c) against
 * the C library's own float arithmetic (ldexp, round, int -> float), over millions of
 * bit patterns and raw values, plus the edges (ties, subnormals, int32 limits, NaN/Inf).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <math.h>

#include "fw_f32bits.h"

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint32_t next32(void) {
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

static float bits2f(uint32_t b) {
    float v;
    memcpy(&v, &b, sizeof v);
    return v;
}

static uint32_t f2bits(float v) {
    uint32_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

/* reference: classify with the C library, round half away from zero with round() */
static void check_to_q(uint32_t bits, uint8_t frac) {
    const float f = bits2f(bits);
    int32_t raw = 12345;
    const fw_f32_class c = fw_f32bits_to_q(bits, frac, &raw);
    if (isnan(f)) {
        if (c != FW_F32_NAN || raw != 0) {
            fail_msg("bits 0x%08x: NaN not flagged (class %d raw %d)", bits, c, raw);
        }
        return;
    }
    if (isinf(f)) {
        if (c != FW_F32_INF || raw != 0) {
            fail_msg("bits 0x%08x: Inf not flagged (class %d raw %d)", bits, c, raw);
        }
        return;
    }
    const double d = round(ldexp((double)f, frac)); /* exact: double has the range */
    fw_f32_class want = FW_F32_OK;
    int32_t ref;
    if (d > 2147483647.0) {
        want = FW_F32_SATURATED;
        ref = INT32_MAX;
    } else if (d < -2147483648.0) {
        want = FW_F32_SATURATED;
        ref = INT32_MIN;
    } else {
        ref = (int32_t)d;
    }
    if (c != want || raw != ref) {
        fail_msg("bits 0x%08x (%.9g) frac %u: got %d class %d, want %d class %d", bits, (double)f,
                 frac, raw, c, ref, want);
    }
}

static void check_to_bits(int32_t raw, uint8_t frac) {
    /* (float)raw rounds to nearest even; the power-of-two scale is then exact */
    const uint32_t ref = f2bits(ldexpf((float)raw, -(int)frac));
    const uint32_t got = fw_q_to_f32bits(raw, frac);
    if (got != ref) {
        fail_msg("raw %d frac %u: got 0x%08x want 0x%08x", raw, frac, got, ref);
    }
}

static void check_scale(int32_t raw, uint8_t frac, int32_t mul) {
    double d = round((double)raw * (double)mul / ldexp(1.0, frac)); /* exact below 2^53 */
    d = d > 32767.0 ? 32767.0 : d < -32768.0 ? -32768.0 : d;
    const int16_t got = fw_q_scale_i16(raw, frac, mul);
    if ((double)got != d) {
        fail_msg("raw %d frac %u mul %d: got %d want %.0f", raw, frac, mul, got, d);
    }
}

static const uint8_t fracs[] = {0, 1, 8, 12, 16, 20, 24, 28, 31};

static void test_to_q_random_bits(void **state) {
    (void)state;
    for (unsigned i = 0; i < 2000000u; i++) {
        check_to_q(next32(), fracs[i % (sizeof fracs)]);
    }
}

static void test_to_q_random_values(void **state) {
    (void)state;
    /* values in the useful range (|v| < 2^16) with every fraction, including exact ties */
    for (unsigned i = 0; i < 1000000u; i++) {
        const uint8_t frac = fracs[i % (sizeof fracs)];
        const float v = (float)((int32_t)next32() >> 8) / 256.0f;
        check_to_q(f2bits(v), frac);
        check_to_q(f2bits(ldexpf((float)((int32_t)next32() >> 20) + 0.5f, -(int)frac)), frac);
    }
}

static void test_to_q_edges(void **state) {
    (void)state;
    const float vals[] = {0.0f,           -0.0f,          0.5f,          -0.5f,
                          1.5f,           -1.5f,          2.5f,          -2.5f,
                          0.49999997f,    1e-45f,         -1e-45f,       1.17549435e-38f,
                          3.4028235e38f,  -3.4028235e38f, 2147483520.0f, 2147483648.0f,
                          -2147483648.0f, -2147483904.0f, 521.73913f,    -521.73913f,
                          1e30f,          -1e30f};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        for (size_t k = 0; k < sizeof fracs; k++) {
            check_to_q(f2bits(vals[i]), fracs[k]);
        }
    }
    const uint32_t specials[] = {0x7F800000u, 0xFF800000u, 0x7FC00000u, 0x7F800001u,
                                 0xFFFFFFFFu, 0x00000001u, 0x80000001u, 0x007FFFFFu};
    for (size_t i = 0; i < sizeof specials / sizeof specials[0]; i++) {
        check_to_q(specials[i], 16);
    }
    int32_t raw;
    assert_int_equal(fw_f32bits_to_q(f2bits(2147483648.0f), 0, &raw), FW_F32_SATURATED);
    assert_int_equal(raw, INT32_MAX);
    assert_int_equal(fw_f32bits_to_q(f2bits(-2147483648.0f), 0, &raw), FW_F32_OK);
    assert_int_equal(raw, INT32_MIN);
    assert_int_equal(fw_f32bits_to_q(f2bits(2.5f), 0, &raw), FW_F32_OK);
    assert_int_equal(raw, 3); /* half away from zero */
    assert_int_equal(fw_f32bits_to_q(f2bits(-2.5f), 0, &raw), FW_F32_OK);
    assert_int_equal(raw, -3);
    /* frac beyond 31 is treated as 31 */
    assert_int_equal(fw_f32bits_to_q(f2bits(0.25f), 200, &raw), FW_F32_OK);
    assert_int_equal(raw, 1 << 29);
}

static void test_to_bits_random(void **state) {
    (void)state;
    for (unsigned i = 0; i < 2000000u; i++) {
        const uint32_t r = next32();
        check_to_bits((int32_t)r, (uint8_t)(i % 32u));
        check_to_bits((int32_t)r >> (r & 31u), (uint8_t)((i / 32u) % 32u)); /* small ones */
    }
}

static void test_to_bits_edges(void **state) {
    (void)state;
    const int32_t vals[] = {0,          1,          -1,         INT32_MAX, INT32_MIN, INT32_MIN + 1,
                            16777216,   16777217,   16777219,   -16777217, 33554435,  0x7FFFFFC0,
                            0x7FFFFF80, 0x40000040, -0x40000040};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        for (uint8_t f = 0; f < 32; f++) {
            check_to_bits(vals[i], f);
        }
    }
    assert_int_equal(fw_q_to_f32bits(0, 16), 0u); /* +0, never -0 */
    assert_int_equal(fw_q_to_f32bits(1 << 16, 16), 0x3F800000u);
    assert_int_equal(fw_q_to_f32bits(-(3 << 15), 16), f2bits(-1.5f));
}

static void test_scale_i16(void **state) {
    (void)state;
    const int32_t muls[] = {1, 10, 100, 1000, -1000};
    for (unsigned i = 0; i < 1000000u; i++) {
        const uint32_t r = next32();
        check_scale((int32_t)r >> (r & 31u), (uint8_t)(i % 40u), muls[i % 5u]);
    }
    const int32_t edges[] = {0, 1, -1, INT32_MAX, INT32_MIN, 32767, -32768, 3276750, -3276850};
    for (size_t i = 0; i < sizeof edges / sizeof edges[0]; i++) {
        for (uint8_t f = 0; f <= 62; f++) {
            check_scale(edges[i], f, 10);
            check_scale(edges[i], f, 1000);
        }
    }
    assert_int_equal(fw_q_scale_i16(5, 1, 1), 3);   /* 2.5 -> 3 */
    assert_int_equal(fw_q_scale_i16(-5, 1, 1), -3); /* -2.5 -> -3 */
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_to_q_random_bits), cmocka_unit_test(test_to_q_random_values),
        cmocka_unit_test(test_to_q_edges),       cmocka_unit_test(test_to_bits_random),
        cmocka_unit_test(test_to_bits_edges),    cmocka_unit_test(test_scale_i16),
    };
    return cmocka_run_group_tests_name("f32bits", tests, NULL, NULL);
}
