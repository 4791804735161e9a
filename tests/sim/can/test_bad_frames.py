"""Bad frames on the bus: counted, no effect on the output, process alive. Lockstep runs are
deterministic, so a run with bad frames must produce exactly the output of the same run
without them."""
import random
import struct

from simlib import (HEARTBEAT_ID, command_id, frame, frc_id, run_sim, setpoint_id, standard_script)

VARIANT = "float-50"


def bad_cases(dev=0):
    """(frame, passes the firmware's CAN filters) for every protocol case of docs/can-protocol.md."""
    f = lambda v: struct.pack("<f", v)
    nan = struct.pack("<I", 0x7FC00000)
    return [
        (frame(setpoint_id(dev), f(400.0)[:3]), True),          # setpoint DLC 3
        (frame(setpoint_id(dev), f(400.0) + b"\0"), True),      # setpoint DLC 5
        (frame(setpoint_id(dev), nan), True),                   # NaN
        (frame(setpoint_id(dev), f(float("inf"))), True),       # +Inf
        (frame(setpoint_id(dev), f(float("-inf"))), True),      # -Inf
        (frame(setpoint_id(dev), f(1000.0)), True),             # beyond free speed
        (frame(setpoint_id(dev), f(-1000.0)), True),
        (frame(command_id(dev), b""), True),                    # command DLC 0
        (frame(command_id(dev), b"\x00\x00"), True),            # command DLC 2
        (frame(command_id(dev), b"\x07"), True),                # unknown command
        (frame(frc_id(1, 2, dev), b"\x01"), True),              # identity request DLC 1
        (frame(frc_id(1, 9, dev), b"\x01\x02"), True),          # unknown API index
        (frame(frc_id(5, 0, dev), b"\x01"), True),              # unknown API class
        (frame(HEARTBEAT_ID, b"\0\0\0\0\x12"), True),           # heartbeat DLC 5
        (frame(HEARTBEAT_ID, b""), True),                       # heartbeat DLC 0
        (frame(setpoint_id(dev + 1), f(100.0)), False),         # another device's setpoint
        (frame(command_id(dev + 5), b"\x00"), False),           # another device's disable
        (frame(frc_id(1, 0, dev, manufacturer=9), f(0.0)), False),  # other manufacturer
    ]


def garbage(n, seed, dev=0):
    """Random frames: random 29-bit IDs (the kernel filter drops nearly all), plus random frames
    addressed to this device in API classes the protocol does not use (the firmware must reject)."""
    rnd = random.Random(seed)
    out = []
    for _ in range(n):
        data = bytes(rnd.randrange(256) for _ in range(rnd.randrange(9)))
        if rnd.random() < 0.5:
            cid = rnd.randrange(1 << 29)
            if cid in (0, HEARTBEAT_ID) or (cid & 0x1FFF003F) == (frc_id(0, 0, dev) & 0x1FFF003F):
                continue
            out.append((frame(cid, data), False))
        else:
            cid = frc_id(rnd.randrange(3, 64), rnd.randrange(16), dev)
            out.append((frame(cid, data), True))
    return out


def test_bad_and_garbage_frames_are_counted_and_change_nothing():
    base_rows, base_st = run_sim("bad-base", VARIANT, standard_script(), 1.0)
    s = standard_script()
    cases = bad_cases() + garbage(400, seed=5)
    # Spread the bad frames over 150..850 ms, a few per tick, while the loop is enabled.
    for i, (fr, _) in enumerate(cases):
        s.at(150 + (i * 700) // len(cases), fr)
    rows, st = run_sim("bad", VARIANT, s, 1.0)
    expected = sum(1 for _, passes in cases if passes)
    assert st["rejected_frames"] == expected
    assert st["frames_rx"] == base_st["frames_rx"] + expected  # the rest never got past the kernel
    assert st["rx_overflows"] == 0 and st["state"] == base_st["state"] == 1
    assert len(rows) == len(base_rows)
    for a, b in zip(rows, base_rows):
        assert (a["u"], a["duty"], a["xhat"], a["state"]) == (b["u"], b["duty"], b["xhat"], b["state"]), \
            "bad frames changed the output at t=%.3f" % a["t"]
