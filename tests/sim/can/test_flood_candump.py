"""Flooding the bus, and watching the firmware's status frames with can-utils' candump."""
import json
import re
import signal
import statistics
import subprocess
import time

import cantools
import pytest

from simlib import (DBC, IFACE, STATE_ENABLED, WORK, sim_bin, standard_script, status0_id, status1_id)

FLOOD_N = 100000


def softnet_drops():
    # Per-CPU backlog drops (second column, hex): frames lost before reaching any socket.
    total = 0
    with open("/proc/net/softnet_stat") as f:
        for line in f:
            total += int(line.split()[1], 16)
    return total


def start_sim(name, variant, script, extra=()):
    WORK.mkdir(parents=True, exist_ok=True)
    spath = script.write(WORK / (name + ".script"))
    stats = WORK / (name + ".json")
    cmd = [sim_bin(variant), "--interface", IFACE, "--script", str(spath), "--stats", str(stats)] + list(extra)
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    line = p.stderr.readline()
    assert "ready" in line, "flywheel-sim did not start: " + line + p.stderr.read()
    return p, stats


@pytest.mark.parametrize("variant", ["float-1000", "fixed-50"])
def test_flood_no_missed_step_every_drop_counted(variant):
    # A tiny socket buffer so the flood can overflow it: any drop must be counted, not lost.
    p, stats = start_sim("flood-" + variant, variant, standard_script(),
                         ["--mode", "lockstep", "--rcvbuf", "4096", "--log", str(WORK / "flood.csv"),
                          "--log-every", "1000"])
    sd0 = softnet_drops()
    # Frames addressed to device 0 in an unused API class (3): each one reaching the firmware
    # is rejected. cangen polls on ENOBUFS, so all FLOOD_N frames are sent.
    g = subprocess.run(["cangen", IFACE, "-e", "-g", "0", "-p", "100", "-I", "02080C00", "-L", "8", "-D", "r",
                        "-n", str(FLOOD_N)], capture_output=True, text=True, timeout=600)
    assert g.returncode == 0, g.stderr
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    st = json.loads(stats.read_text())
    lost_before_sockets = softnet_drops() - sd0
    # Every frame for this controller (the flood and the script's) is accounted for: received,
    # dropped at the socket (SO_RXQ_OVFL) or in the kernel backlog.
    assert st["frames_rx"] + st["kernel_drops"] + lost_before_sockets == FLOOD_N + st["script_to_fw"], st
    # Every frame received went to the firmware: all but the script's valid frames must show up
    # as rejected or as ring overflows.
    bad = st["rejected_frames"] + st["rx_overflows"]
    to_fw = st["frames_rx"] - st["rx_after_stop"]
    assert to_fw - st["script_to_fw"] <= bad <= to_fw, st
    # No missed control step in lockstep, no overrun.
    step = 1000 // st["control_hz"]
    assert st["ticks"] > 0 and st["control_steps"] == st["ticks"] // step
    assert st["overruns"] == 0
    # Status frames kept their rate (docs/can-protocol.md): status 0 every 10 ms, status 1 and
    # status 2 every 100 ms of simulated time, none refused by the socket.
    assert st["tx_dropped"] == 0
    expect = st["ticks"] / 10 + 2 * st["ticks"] / 100
    assert abs(st["frames_tx"] - expect) <= 2, (st["frames_tx"], expect)


def candump_start(ids):
    filt = ",".join("%08X:1FFFFFFF" % i for i in ids)
    c = subprocess.Popen(["candump", "-L", "%s,%s" % (IFACE, filt)], stdout=subprocess.PIPE, text=True)
    time.sleep(0.3)
    return c


def candump_stop(c):
    c.send_signal(signal.SIGINT)
    out, _ = c.communicate(timeout=30)
    frames = []
    for line in out.splitlines():
        m = re.match(r"\((\d+\.\d+)\) \S+ ([0-9A-F]{8})#([0-9A-F]*)", line)
        if m:
            frames.append((float(m.group(1)), int(m.group(2), 16), bytes.fromhex(m.group(3))))
    return frames


def test_candump_status_periods_real_time_and_dbc_decode():
    db = cantools.database.load_file(str(DBC))
    c = candump_start([status0_id(0), status1_id(0)])
    p, stats = start_sim("candump-rt", "float-50", standard_script(),
                         # A Linux host (here an emulated one) is no RTOS: allow the handler
                         # 20 ms before calling it an overrun; periods are what is checked.
                         ["--mode", "realtime", "--overrun-us", "20000", "--duration", "2.0", "--status0-period", "10",
                          "--status1-period", "50"])
    p.communicate(timeout=120)
    assert p.returncode == 0
    frames = candump_stop(c)
    for fid, period in ((status0_id(0), 0.010), (status1_id(0), 0.050)):
        ts = [t for t, i, _ in frames if i == fid]
        assert len(ts) > 10, "few frames of %08X" % fid
        gaps = [b - a for a, b in zip(ts, ts[1:])]
        assert abs(statistics.median(gaps) - period) < 0.0015, "median gap %.4f s" % statistics.median(gaps)
    # Every frame decodes with the DBC; the last status 0 says ENABLED near 400 rad/s.
    decoded = [db.get_message_by_frame_id(i).decode(d, decode_choices=False) for _, i, d in frames]
    last0 = [dec for (_, i, _), dec in zip(frames, decoded) if i == status0_id(0)][-1]
    state = [v for k, v in last0.items() if "state" in k.lower()]
    est = [v for k, v in last0.items() if "xhat" in k.lower() or "estim" in k.lower()]
    assert state == [STATE_ENABLED], last0
    assert len(est) == 1 and abs(est[0] - 400.0) < 4.0, last0


def test_candump_status_counts_lockstep():
    c = candump_start([status0_id(0), status1_id(0)])
    p, stats = start_sim("candump-ls", "fixed-1000", standard_script(), ["--mode", "lockstep", "--duration", "1.0"])
    p.communicate(timeout=120)
    assert p.returncode == 0
    time.sleep(0.3)
    frames = candump_stop(c)
    n0 = sum(1 for _, i, _ in frames if i == status0_id(0))
    n1 = sum(1 for _, i, _ in frames if i == status1_id(0))
    # 1 s of simulated time: 100 status 0 (10 ms) and 10 status 1 (100 ms).
    assert n0 == 100 and n1 == 10, (n0, n1)
