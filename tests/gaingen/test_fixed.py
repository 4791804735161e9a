"""Fixed-point constants (fw_qcoef semantics of firmware/control/fw_gains.h):
  out_raw = round_half_away(mul * in_raw / 2^shift),  c = mul * 2^(in_frac - out_frac - shift)
They must reproduce the float gains to ~2^-30 relative, use the most precise shift, keep
|mul| <= 2^31-1 and shift in [0, 62], and use formats that hold a few times r_max / u_max."""
import math
import random

import pytest

from conftest import gaingen_json, scalar
from test_vs_wpimath import BASE, CONFIGS, to_args

INT32_MAX = 2**31 - 1
HEADROOM = 4  # documented in tools/gaingen/README.md

EXTRA = [
    ("tiny-kalman-1khz", dict(motor="NEO", motor_count=2, moi=0.00032, gearing=1.0, dt=[0.001],
                              model_std=0.3, meas_std=0.05)),
    ("ad-one", dict(kv=0.0, ka=0.01, dt=[0.001])),
]
ALL = CONFIGS + EXTRA


def coefs(rate):
    """(name, float value, in_frac, out_frac) for each fw_qcoef."""
    fx = rate["fixed"]
    v, u = fx["vel_frac"], fx["volt_frac"]
    return [("ad", scalar(rate["Ad"]), v, v), ("bd", scalar(rate["Bd"]), u, v),
            ("kalman_k", scalar(rate["kalman_K"]), v, v), ("lqr_k", scalar(rate["lqr_K"]), v, u),
            ("ff_r", scalar(rate["ff_r"]), v, u), ("ff_rprev", scalar(rate["ff_rprev"]), v, u),
            ("enc_vel", rate["enc_vel"], 0, v)]


def apply(q, in_raw):
    """fw_gains.h: round half away from zero of mul*in_raw/2^shift, exact integers."""
    num = q["mul"] * in_raw
    den = 1 << q["shift"]
    mag = (2 * abs(num) + den) // (2 * den)
    return mag if num >= 0 else -mag


@pytest.mark.parametrize("cfg", [c for _, c in ALL], ids=[n for n, _ in ALL])
def test_fixed_reproduces_float(cfg):
    js = gaingen_json(to_args({**BASE, **cfg}))
    rng = random.Random(1)
    for hz, rate in js["rates"].items():
        fx = rate["fixed"]
        assert fx == rate["fixed"] and js["rates"][hz]["fixed"]["vel_frac"] == js["fixed"]["vel_frac"]
        vf, uf = fx["vel_frac"], fx["volt_frac"]
        # Formats: the largest frac (<= 30) leaving HEADROOM x the limit inside int32.
        for frac, limit in ((vf, rate["r_max"]), (uf, rate["u_max"])):
            assert 0 <= frac <= 30
            assert HEADROOM * limit * 2**frac <= INT32_MAX
            assert frac == 30 or HEADROOM * limit * 2**(frac + 1) > INT32_MAX
        assert fx["u_max"] == math.floor(rate["u_max"] * 2**uf)
        assert fx["r_max"] == math.floor(rate["r_max"] * 2**vf)
        for name, c, fin, fout in coefs(rate):
            q = fx[name]
            assert isinstance(q["mul"], int) and isinstance(q["shift"], int)
            assert abs(q["mul"]) <= INT32_MAX and 0 <= q["shift"] <= 62, (hz, name, q)
            back = q["mul"] * 2.0 ** (fin - fout - q["shift"])
            if c == 0.0:
                assert q["mul"] == 0
                continue
            # Maximal precision: one more bit of shift would overflow mul (or shift is at 62).
            if q["shift"] < 62:
                assert abs(round(c * 2.0 ** (q["shift"] + 1 + fout - fin))) > INT32_MAX, (hz, name)
                assert abs(back - c) <= abs(c) * 2.0**-30, (hz, name, back, c)
            # Applied to raw values it is the float product to within one output LSB.
            in_limit = INT32_MAX if fin != 0 else 100000
            for _ in range(200):
                x = rng.randint(-in_limit, in_limit)
                want = c * x * 2.0 ** (fout - fin)
                got = apply(q, x)
                assert abs(got - want) <= 0.5 + abs(want) * 2.0**-30 + 1e-9, (hz, name, x)


def test_tiny_kalman_gain_is_exact():
    js = gaingen_json(to_args({**BASE, **EXTRA[0][1]}))
    k = scalar(js["kalman_K"])
    assert 1e-4 < k < 2e-3  # the case this exists for
    q = js["fixed"]["kalman_k"]
    assert abs(q["mul"]) >= 2**30  # full 31-bit precision even though k is small
    assert abs(q["mul"] * 2.0 ** -q["shift"] - k) <= k * 2.0**-30


def test_ad_of_one_does_not_overflow():
    """kV = 0: Ad is exactly 1, where shift 31 would need mul = 2^31 (one past int32)."""
    js = gaingen_json(to_args({**BASE, **EXTRA[1][1]}))
    assert scalar(js["Ad"]) == 1.0
    assert js["fixed"]["ad"] == {"mul": 2**30, "shift": 30}
