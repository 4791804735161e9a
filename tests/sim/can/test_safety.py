"""Safety end to end over vcan: every disable path cuts the output within its deadline."""
import pytest

from simlib import (STATE_ENABLED, Script, frame, heartbeat, run_sim, setpoint, standard_script)

VARIANT = "fixed-50"  # the coarser control rate: the deadlines must hold at 50 Hz too


def rows_between(rows, t0, t1):
    return [r for r in rows if t0 <= r["t"] < t1]


def assert_enabled_driving(rows, t0, t1):
    w = rows_between(rows, t0, t1)
    assert w and all(r["state"] == STATE_ENABLED and r["duty"] != 0.0 for r in w)


def assert_off_from(rows, t0):
    w = [r for r in rows if r["t"] >= t0]
    assert w and all(r["duty"] == 0.0 and r["u"] == 0.0 and r["state"] != STATE_ENABLED for r in w), \
        "output not 0 from t=%.3f: first bad row %s" % (t0, next(r for r in w if r["duty"] != 0.0))


@pytest.mark.parametrize("variant", ["fixed-50", "float-1000"])
def test_heartbeat_stop_cuts_output_within_100ms(variant):
    # Last heartbeat at 580 ms; the setpoint keeps coming.
    rows, _ = run_sim("hb-stop-" + variant, variant, standard_script(hb_until=600), 1.0)
    assert_enabled_driving(rows, 0.5, 0.6)
    assert_off_from(rows, 0.580 + 0.100 + 0.001)


@pytest.mark.parametrize("variant", ["fixed-50", "float-1000"])
def test_broadcast_disable_cuts_output_at_next_tick(variant):
    s = standard_script().at(600, frame(0x00000000))
    rows, _ = run_sim("bcast-" + variant, variant, s, 0.8)
    assert_enabled_driving(rows, 0.5, 0.6)
    # The frame goes on the bus at tick 600 and is handled in that tick: output 0 from the
    # next tick on; it stays latched (the robot is never seen disabled in this script).
    off = rows_between(rows, 0.601, 0.8)
    assert off and all(r["duty"] == 0.0 and r["state"] != STATE_ENABLED for r in off)


def test_stale_setpoint_disables():
    rows, _ = run_sim("stale", VARIANT, standard_script(sp_until=600), 1.0)
    assert_enabled_driving(rows, 0.5, 0.6)
    # Last setpoint at 580 ms, default timeout 100 ms.
    assert_off_from(rows, 0.580 + 0.100 + 0.020 + 0.001)
    assert all(int(r["faults"]) & 0x40 for r in rows if r["t"] >= 0.72), "setpoint inhibit bit 6"


def test_reenable_without_voltage_jump():
    # Robot disabled (heartbeat enabled bit clear) from 600 to 800 ms, then enabled again.
    s = (Script().every(0, 600, 20, heartbeat()).every(600, 800, 20, heartbeat(enabled=False))
         .every(800, None, 20, heartbeat()).every(100, None, 20, setpoint(0, 400.0)))
    rows, _ = run_sim("reenable", VARIANT, s, 1.2)
    steady_u = rows_between(rows, 0.55, 0.6)[-1]["u"]
    assert_off_from_window = rows_between(rows, 0.62, 0.8)
    assert all(r["duty"] == 0.0 for r in assert_off_from_window)
    # The first control step after re-enabling applies the first voltage.
    again = [r for r in rows if r["t"] >= 0.8 and r["state"] == STATE_ENABLED and r["duty"] != 0.0]
    assert again, "did not re-enable"
    first_u = again[0]["u"]
    # The wheel coasted only a little: the first voltage after re-enabling is near the steady
    # voltage, not a step to the clamp.
    assert abs(first_u - steady_u) < 1.0, "u %.3f V after re-enable vs %.3f V before" % (first_u, steady_u)
    assert max(r["u"] for r in again[:200]) < steady_u + 1.5
