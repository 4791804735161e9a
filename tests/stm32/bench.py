#!/usr/bin/env python3
"""bench-stm32: instruction counts under qemu-system-arm -icount shift=0 and image sizes.

With -icount shift=0 every guest instruction takes 1 ns of virtual time, so
instructions = SysTick ticks * 1e9 / f_SysTick, f_SysTick measured by each image with a
NOP loop of known length (168 MHz on netduinoplus2, 120 MHz on netduino2).
"""
import argparse
import subprocess
import sys


def qemu(q, machine, elf):
    r = subprocess.run([q, "-M", machine, "-nographic", "-monitor", "none", "-serial", "none",
                        "-icount", "shift=0", "-semihosting-config", "enable=on,target=native",
                        "-kernel", elf], capture_output=True, text=True, timeout=300)
    out = r.stdout + r.stderr
    if r.returncode != 0 or "END" not in out:
        sys.exit(f"bench-stm32: {elf} on {machine} failed (exit {r.returncode}):\n{out[-1500:]}")
    kv = {}
    for line in out.splitlines():
        p = line.split()
        if len(p) == 2 and p[1].isdigit():
            kv[p[0]] = int(p[1])
    return kv


def per_step(kv, name):
    ns_per_tick = 1e9 / kv["systick_hz"]
    return (kv[f"{name}_step_ticks"] - kv[f"{name}_base_ticks"]) * ns_per_tick / kv["steps"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--size", required=True)
    ap.add_argument("--f405", required=True)
    ap.add_argument("--f205", required=True)
    ap.add_argument("--f405-tick", required=True)
    ap.add_argument("--f205-tick", required=True)
    ap.add_argument("--f405-image", required=True)
    a = ap.parse_args()

    m4 = qemu(a.qemu, "netduinoplus2", a.f405)
    m3 = qemu(a.qemu, "netduino2", a.f205)
    print(f"bench: m4f_float_step_instructions {per_step(m4, 'f32'):.1f} instructions")
    print(f"bench: m3_fixed_step_instructions {per_step(m3, 'q'):.1f} instructions")
    print(f"bench: m3_softfloat_step_instructions {per_step(m3, 'f32'):.1f} instructions")
    print(f"bench: m4f_fixed_step_instructions {per_step(m4, 'q'):.1f} instructions")

    # The real tick ISR and drivers, controller enabled, one received frame per tick.
    t4 = qemu(a.qemu, "netduinoplus2", a.f405_tick)
    t2 = qemu(a.qemu, "netduino2", a.f205_tick)
    for kv, elf in ((t4, a.f405_tick), (t2, a.f205_tick)):
        if kv["state"] != 1 or kv["rejected"] != 0:
            sys.exit(f"bench-stm32: {elf}: controller not enabled (state {kv['state']}, "
                     f"rejected {kv['rejected']}): the tick figure would not be the control path")
    print(f"bench: tick_isr_worst_instructions "
          f"{t4['tick_real_worst_ticks'] * 1e9 / t4['systick_hz']:.0f} instructions")
    print(f"bench: tick_isr_mean_instructions "
          f"{t4['tick_real_mean_ticks'] * 1e9 / t4['systick_hz']:.0f} instructions")
    print(f"bench: m3_fixed_tick_isr_worst_instructions "
          f"{t2['tick_real_worst_ticks'] * 1e9 / t2['systick_hz']:.0f} instructions")

    # The port's own share of a tick: single driver calls (F405, real drivers).
    for name in ("hal_can_send", "hal_encoder_read", "hal_battery_mv", "hal_motor_set_duty",
                 "hal_clock_us"):
        print(f"bench: f405_{name}_instructions "
              f"{t4[name + '_ticks'] * 1e9 / t4['systick_hz']:.0f} instructions")

    out = subprocess.run([a.size, "-A", a.f405_image], capture_output=True, text=True,
                         check=True).stdout
    sec = {}
    for line in out.splitlines():
        p = line.split()
        if len(p) >= 3 and p[0].startswith(".") and p[1].isdigit():
            sec[p[0]] = int(p[1])
    flash = sec.get(".isr_vector", 0) + sec.get(".text", 0) + sec.get(".ARM.exidx", 0) + sec.get(".data", 0)
    ram = sec.get(".stack", 0) + sec.get(".data", 0) + sec.get(".bss", 0) + sec.get(".heap", 0)
    print(f"bench: f405_flash_bytes {flash} bytes")
    print(f"bench: f405_ram_bytes {ram} bytes")
    print(f"bench: f405_ram_bytes_without_stack {ram - sec.get('.stack', 0)} bytes")


if __name__ == "__main__":
    main()
