/*
 * test_q_primitives.c - fw_q.h's saturating/rounding primitives at and around every
 * boundary, against long double / __int128 references computed here (libfixmath style:
 * exhaustive on small ranges, every power-of-two edge on the large ones).
 * Built with ASan + UBSan, no recovery: any overflow or bad shift aborts the test.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "fw_q.h"

static int64_t ref_sat32(__int128 v) {
    return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int64_t)v;
}

/* round half away from zero of v / 2^s, exact: long double holds 64-bit integers and
 * v / 2^s exactly; roundl() rounds ties away from zero. */
static int64_t ref_rshift_round(int64_t v, unsigned s) {
    long double q = ldexpl((long double)v, -(int)s);
    return (int64_t)roundl(q);
}

static void check_rshift(int64_t v, unsigned s) {
    const int64_t got = fw_q_rshift_round(v, s);
    const int64_t want = ref_rshift_round(v, s);
    if (got != want) {
        fail_msg("rshift_round(%lld, %u) = %lld, want %lld", (long long)v, s, (long long)got,
                 (long long)want);
    }
}

static void test_sat32_boundaries(void **state) {
    (void)state;
    const int64_t edges[] = {INT64_MIN,
                             INT64_MIN + 1,
                             -((int64_t)1 << 32),
                             INT32_MIN - 2LL,
                             INT32_MIN - 1LL,
                             INT32_MIN,
                             INT32_MIN + 1LL,
                             -1,
                             0,
                             1,
                             INT32_MAX - 1LL,
                             INT32_MAX,
                             INT32_MAX + 1LL,
                             INT32_MAX + 2LL,
                             (int64_t)1 << 32,
                             INT64_MAX - 1,
                             INT64_MAX};
    for (size_t i = 0; i < sizeof edges / sizeof edges[0]; i++) {
        assert_int_equal(fw_q_sat32(edges[i]), ref_sat32(edges[i]));
    }
}

static void test_rshift_round_exhaustive_small(void **state) {
    (void)state;
    for (unsigned s = 0; s <= 12u; s++) {
        for (int64_t v = -(1 << 14); v <= (1 << 14); v++) {
            check_rshift(v, s);
        }
    }
}

static void test_rshift_round_ties_and_edges(void **state) {
    (void)state;
    for (unsigned s = 0; s <= 70u; s++) {
        const int64_t vals[] = {0, 1, -1, INT64_MAX, INT64_MIN, INT64_MIN + 1, INT64_MAX - 1};
        for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
            check_rshift(vals[i], s);
        }
        if (s == 0u || s > 62u) {
            continue;
        }
        /* around the tie k*2^s + 2^(s-1), for k across the range (both signs) */
        const int64_t half = (int64_t)1 << (s - 1u);
        const int64_t ks[] = {0, 1, 2, 3, 1000, (int64_t)1 << (62u - s)};
        for (size_t i = 0; i < sizeof ks / sizeof ks[0]; i++) {
            for (int64_t d = -2; d <= 2; d++) {
                const int64_t base = ks[i] * ((int64_t)1 << s) + half + d;
                if (ks[i] == ((int64_t)1 << (62u - s)) && d > 0) {
                    continue; /* would pass 2^62 + 2^(s-1) + d: still fine, keep in range */
                }
                check_rshift(base, s);
                check_rshift(-base, s);
            }
        }
    }
}

static void test_rounding_is_symmetric(void **state) {
    (void)state;
    /* no bias from an arithmetic shift of a negative value: f(-v) == -f(v) */
    for (unsigned s = 1; s <= 62u; s++) {
        for (int64_t v = 0; v < 4096; v++) {
            assert_int_equal(fw_q_rshift_round(-v, s), -fw_q_rshift_round(v, s));
        }
        assert_int_equal(fw_q_rshift_round(-INT64_MAX, s), -fw_q_rshift_round(INT64_MAX, s));
    }
}

static void check_mul(int32_t mul, uint8_t shift, int32_t x) {
    const fw_qcoef c = {mul, shift};
    const __int128 p = (__int128)mul * x;
    const int64_t want = (int64_t)roundl(ldexpl((long double)p, -(int)shift));
    const int64_t got = fw_q_mul(c, x);
    if (got != want) {
        fail_msg("fw_q_mul(%d >> %u, %d) = %lld, want %lld", mul, shift, x, (long long)got,
                 (long long)want);
    }
}

static void test_mul_extremes(void **state) {
    (void)state;
    const int32_t ms[] = {INT32_MIN, INT32_MIN + 1, -1000000007,   -3,       -1, 0, 1, 2,
                          3,         1355671306,    INT32_MAX - 1, INT32_MAX};
    const int32_t xs[] = {INT32_MIN, INT32_MIN + 1, -65536,        -3,       -2, -1, 0, 1, 2, 3,
                          65535,     273541565,     INT32_MAX - 1, INT32_MAX};
    for (unsigned s = 0; s <= 255u; s += s < 70u ? 1u : 37u) { /* gains stop at 62 */
        for (size_t i = 0; i < sizeof ms / sizeof ms[0]; i++) {
            for (size_t j = 0; j < sizeof xs / sizeof xs[0]; j++) {
                check_mul(ms[i], (uint8_t)s, xs[j]);
            }
        }
    }
}

static void test_mul_pseudorandom(void **state) {
    (void)state;
    uint64_t z = 0x9e3779b97f4a7c15u;
    for (int i = 0; i < 200000; i++) {
        z ^= z << 13;
        z ^= z >> 7;
        z ^= z << 17;
        const int32_t m = (int32_t)(uint32_t)z;
        const int32_t x = (int32_t)(uint32_t)(z >> 32);
        check_mul(m, (uint8_t)((z >> 20) % 63u), x >> ((z >> 8) % 31u));
    }
}

static void test_add_sub_clamp(void **state) {
    (void)state;
    const int32_t v[] = {INT32_MIN, INT32_MIN + 1, -2, -1, 0, 1, 2, INT32_MAX - 1, INT32_MAX};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        for (size_t j = 0; j < sizeof v / sizeof v[0]; j++) {
            assert_int_equal(fw_q_add_sat(v[i], v[j]), ref_sat32((__int128)v[i] + v[j]));
            assert_int_equal(fw_q_sub_sat(v[i], v[j]), ref_sat32((__int128)v[i] - v[j]));
            const int64_t lim = v[j] < 0 ? 0 : v[j];
            const int64_t want = v[i] > lim ? lim : v[i] < -lim ? -lim : v[i];
            assert_int_equal(fw_q_clamp_sym(v[i], v[j]), want);
        }
    }
    assert_int_equal(fw_q_clamp_sym(INT64_MAX, INT32_MAX), INT32_MAX);
    assert_int_equal(fw_q_clamp_sym(INT64_MIN, INT32_MAX), -INT32_MAX);
    assert_int_equal(fw_q_clamp_sym(INT64_MIN, -5), 0);
}

static void test_add64_sat(void **state) {
    (void)state;
    const int64_t v[] = {INT64_MIN, INT64_MIN + 1,    -((int64_t)1 << 62), -1,       0,
                         1,         (int64_t)1 << 62, INT64_MAX - 1,       INT64_MAX};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        for (size_t j = 0; j < sizeof v / sizeof v[0]; j++) {
            const __int128 t = (__int128)v[i] + v[j];
            const int64_t want = t > INT64_MAX ? INT64_MAX : t < INT64_MIN ? INT64_MIN : (int64_t)t;
            assert_true(fw_q_add64_sat(v[i], v[j]) == want);
        }
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sat32_boundaries),
        cmocka_unit_test(test_rshift_round_exhaustive_small),
        cmocka_unit_test(test_rshift_round_ties_and_edges),
        cmocka_unit_test(test_rounding_is_symmetric),
        cmocka_unit_test(test_mul_extremes),
        cmocka_unit_test(test_mul_pseudorandom),
        cmocka_unit_test(test_add_sub_clamp),
        cmocka_unit_test(test_add64_sat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
