"""Closed loop over real SocketCAN (vcan): scripted roboRIO frames travel through the kernel
and the firmware's filters; the firmware drives the simulated flywheel."""
import math

import pytest

from simlib import (STATE_ENABLED, VARIANTS, col, first_t, run_sim, standard_script)

R = 400.0


@pytest.mark.parametrize("variant", VARIANTS)
def test_spin_up_within_1pct_in_half_a_second(variant):
    rows, st = run_sim("loop-" + variant, variant, standard_script(r=R, t_sp=100), 1.2)
    t_en = first_t(rows, lambda r: r["state"] == STATE_ENABLED)
    assert 0.1 <= t_en <= 0.125, "enabled at %s s (setpoint sent at 0.1 s)" % t_en
    # From 0.5 s after enabling on, the true speed stays within 1 % of the reference.
    late = [r for r in rows if r["t"] >= t_en + 0.5]
    worst = max(abs(r["omega_true"] - R) for r in late)
    assert worst < 0.01 * R, "worst |omega - r| after 0.5 s = %.2f rad/s" % worst
    # ... and it got there by spinning up (it was at rest when enabled).
    assert min(col([r for r in rows if r["t"] <= t_en], "omega_true")) == 0.0
    assert max(r["u"] for r in rows) > 11.0, "spin-up should saturate near u_max"
    assert st["control_steps"] == st["ticks"] // (1000 // st["control_hz"])
    assert st["script_lost"] == 0 and st["rejected_frames"] == 0 and st["overruns"] == 0
    assert st["watchdog_expired"] == 0  # kicked every control step


@pytest.mark.parametrize("variant", ["float-1000", "fixed-1000"])
def test_estimate_tracks_true_speed_better_than_encoder(variant):
    # At 1 kHz one encoder count per period is 2*pi/(cpr*1 ms) ~ 3 rad/s: the raw velocity is
    # quantized and noisy; the Kalman estimate should be closer to the true speed. (At 50 Hz
    # the Kalman gain is ~1 with the tutorial's meas_std, so the two nearly coincide.)
    rows, st = run_sim("est-" + variant, variant, standard_script(r=R, t_sp=100), 1.2)
    assert st["control_hz"] == 1000
    # y (row k) measures the speed up to t_k; xhat (row k) is the estimate predicted for t_k + 1 ms.
    idx = [i for i, r in enumerate(rows) if r["t"] >= 0.45 and i + 1 < len(rows)]
    e_y = [rows[i]["y"] - rows[i]["omega_true"] for i in idx]
    e_x = [rows[i]["xhat"] - rows[i + 1]["omega_true"] for i in idx]
    rms = lambda e: math.sqrt(sum(v * v for v in e) / len(e))
    assert rms(e_x) < 0.5 * rms(e_y), "estimate RMS %.3f, encoder RMS %.3f rad/s" % (rms(e_x), rms(e_y))
