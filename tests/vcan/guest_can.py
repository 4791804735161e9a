"""Runs inside with-vcan (from guest_checks.sh): python-can's socketcan Bus on vcan0, each
direction witnessed by can-utils. Writes what it saw as JSON (argv[1]); the host judges it."""
import json
import subprocess
import sys
import time

import can

result = {}
with can.Bus(interface="socketcan", channel="vcan0") as bus:
    # python-can -> candump
    dump = subprocess.Popen(["candump", "-L", "-n", "1", "-T", "20000", "vcan0"],
                            stdout=subprocess.PIPE, text=True)
    msg = can.Message(arbitration_id=0x1ABCDE01, is_extended_id=True, data=[1, 2, 3, 0xFE])
    for _ in range(100):
        bus.send(msg)
        time.sleep(0.1)
        if dump.poll() is not None:
            break
    out, _ = dump.communicate(timeout=30)
    result["candump_saw"] = out.strip()

    # cansend -> python-can (drain our own earlier frames' echoes first: there are none,
    # socketcan does not receive its own frames by default, but other traffic might exist)
    got = None
    for _ in range(100):
        subprocess.run(["cansend", "vcan0", "0C0FFEE1#A5.5A"], check=True)
        m = bus.recv(timeout=0.2)
        if m is not None:
            got = m
            break
    if got is not None:
        result["python_got"] = {"id": got.arbitration_id, "ext": got.is_extended_id,
                                "data": list(got.data), "channel": got.channel}
with open(sys.argv[1], "w") as f:
    json.dump(result, f)
