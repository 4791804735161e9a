"""fw_angle_modulus_f32/_q against the exact remainder, with pi to 400 bits (Machin's
formula on Python integers) and exact rational arithmetic: valid for every float, even
FLT_MAX, where a double reference (fmod with a rounded 2 pi) is meaningless."""
import ctypes
import math
import os
import random
import struct
from fractions import Fraction

import pytest

LIB = os.environ.get("CTL_SO", os.path.join(os.path.dirname(__file__), "../../build/tests/control/libfw_control.so"))


def _arctan_inv(x, bits):
    one = 1 << bits
    s = t = one // x
    n, sign, x2 = 1, -1, x * x
    while t:
        t //= x2
        n += 2
        s += sign * (t // n)
        sign = -sign
    return s


_B = 400
PI = Fraction(4 * (4 * _arctan_inv(5, _B) - _arctan_inv(239, _B)), 1 << _B)
TWO_PI = 2 * PI


def exact_wrap(x):
    """x - 2 pi k in [-pi, pi), x exact (Fraction)."""
    k = math.floor((x + PI) / TWO_PI)
    return x - k * TWO_PI


def f32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


@pytest.fixture(scope="module")
def lib():
    if not os.path.exists(LIB):
        raise AssertionError(f"{LIB} not built (make test-control builds it)")
    so = ctypes.CDLL(LIB)
    so.fw_angle_modulus_f32.restype = ctypes.c_float
    so.fw_angle_modulus_f32.argtypes = [ctypes.c_float]
    so.fw_angle_modulus_q.restype = ctypes.c_int32
    so.fw_angle_modulus_q.argtypes = [ctypes.c_int32, ctypes.c_uint8]
    return so


def floats():
    rng = random.Random(7)
    vals = [3.4028234663852886e38, 1e30, 1e20, 1e12, 16777216.0, 6.2831855, 3.1415927,
            3.1415925, 1.0, 1e-30]
    vals += [f32(math.ldexp(1.0 + rng.random(), e)) for e in range(-20, 128) for _ in range(20)]
    vals += [f32(2 * math.pi * k) for k in range(-2000, 2001)]
    return [f32(v) for v in vals] + [-f32(v) for v in vals]


def test_f32_exact_everywhere(lib):
    below_pi = f32(3.1415925)  # largest float < pi
    worst = 0.0
    for x in floats():
        got = lib.fw_angle_modulus_f32(x)
        assert -below_pi <= got <= below_pi, (x, got)
        want = exact_wrap(Fraction(x))
        err = abs(Fraction(got) - want)
        err = min(err, abs(TWO_PI - err))  # the +-pi seam is one point of the circle
        worst = max(worst, float(err))
        # correctly rounded: half an ulp of the result (2^-62 slack for the Q61 step);
        # at the seam the nearest float inside the range may be a whole ulp away
        ulp = Fraction(2) ** (math.frexp(abs(float(want)))[1] - 24) if want else Fraction(0)
        tol = ulp if abs(got) == below_pi else ulp / 2 + Fraction(1, 1 << 62)
        assert err <= tol, (x, got, float(want), float(err), float(tol))
    assert worst > 0.0  # the check is live: some results are rounded


def test_q_exact(lib):
    rng = random.Random(11)
    for frac in range(0, 32):
        one = Fraction(1, 1 << frac)
        p = math.floor(PI / one)
        vals = [-(2 ** 31), 2 ** 31 - 1, 0, 1, -1] + [rng.randrange(-(2 ** 31), 2 ** 31) for _ in range(2000)]
        for a in vals:
            got = lib.fw_angle_modulus_q(a, frac)
            assert -p <= got <= p, (a, frac, got)
            want = exact_wrap(a * one)
            err = abs(got * one - want)
            err = min(err, abs(TWO_PI - err))
            assert err <= one, (a, frac, got, float(want / one))
