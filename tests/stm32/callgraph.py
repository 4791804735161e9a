#!/usr/bin/env python3
"""Prove the FPU-less build has no soft-float on its control path.

Disassembles an image, builds the static call graph (bl / b.w tail calls / b to another
function's entry), and walks it from the interrupt handlers in the vector table (the tick
ISR first). Fails on any reachable soft-float helper (__aeabi_f*, __aeabi_d*, the
int<->float conversions, libgcc's __*sf*/__*df* routines) and on any indirect call it
cannot follow. A positive control runs the same walk on the float step compiled for the
M3 (bench image), which must find soft-float calls: the checker can see them when present.
Also checks that no image references the heap (malloc / _sbrk).
"""
import argparse
import re
import subprocess
import sys

SOFT_FLOAT = re.compile(
    r"^(__aeabi_[fd]\w*|__aeabi_(i|ui|l|ul)2[fd]\w*"
    r"|__(add|sub|mul|div|neg|eq|ne|lt|le|gt|ge|unord|cmp|extend|trunc|fix|fixuns|float|floatun)"
    r"\w*[sd]f\d?)$")
HEAP = {"malloc", "_malloc_r", "_sbrk", "_sbrk_r", "calloc", "realloc", "free", "_free_r"}
ISR_ROOTS = ["stm32_isr_systick", "stm32_isr_can1_rx0", "stm32_isr_can1_tx", "stm32_isr_can1_sce"]

FUNC = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
INSN = re.compile(r"^\s*([0-9a-f]+):\s+(?:[0-9a-f]{4}\s?){1,2}\s+(\S+)\s*(.*)$")
TARGET = re.compile(r"^([0-9a-f]+) <([^>+]+)(\+0x[0-9a-f]+)?>")


def disassemble(objdump, elf):
    out = subprocess.run([objdump, "-d", "--no-show-raw-insn", elf], capture_output=True,
                         text=True, check=True).stdout
    funcs, cur = {}, None
    for line in out.splitlines():
        m = FUNC.match(line)
        if m:
            cur = m.group(2)
            funcs[cur] = {"calls": set(), "indirect": []}
            continue
        if cur is None:
            continue
        m = re.match(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if not m:
            continue
        mnem, ops = m.group(2), m.group(3)
        base = mnem.split(".")[0]
        if base in ("bl", "b", "blx", "bx") or re.match(r"^b(eq|ne|cs|cc|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)$", base):
            t = TARGET.match(ops)
            if t:
                name, off = t.group(2), t.group(3)
                # A branch into another function's entry is a (tail) call.
                if name != cur and not off:
                    funcs[cur]["calls"].add(name)
                elif base == "bl" and name != cur:
                    funcs[cur]["calls"].add(name)
            elif base in ("blx",):
                funcs[cur]["indirect"].append(f"{m.group(1)}: {mnem} {ops}")
            elif base == "bx" and not ops.startswith("lr"):
                funcs[cur]["indirect"].append(f"{m.group(1)}: {mnem} {ops}")
    return funcs


def reachable(funcs, roots):
    seen, stack, parent = set(), [r for r in roots if r in funcs], {}
    missing = [r for r in roots if r not in funcs]
    while stack:
        f = stack.pop()
        if f in seen:
            continue
        seen.add(f)
        for c in funcs.get(f, {}).get("calls", ()):
            if c not in seen:
                parent.setdefault(c, f)
                stack.append(c)
    return seen, parent, missing


def path(parent, f):
    p = [f]
    while p[-1] in parent:
        p.append(parent[p[-1]])
    return " <- ".join(p)


def soft_float_in(funcs, roots):
    seen, parent, missing = reachable(funcs, roots)
    bad = sorted(f for f in seen if SOFT_FLOAT.match(f))
    indirect = [(f, i) for f in sorted(seen) for i in funcs[f]["indirect"]]
    return seen, bad, indirect, missing, parent


def symbols(nm, elf):
    out = subprocess.run([nm, elf], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--objdump", required=True)
    ap.add_argument("--nm", required=True)
    ap.add_argument("--fixed", required=True, help="F205 flashable image (fixed point)")
    ap.add_argument("--softfloat-control", required=True, help="F205 bench image")
    ap.add_argument("--float", required=True, help="F405 flashable image")
    a = ap.parse_args()
    ok = True

    funcs = disassemble(a.objdump, a.fixed)
    seen, bad, indirect, missing, parent = soft_float_in(funcs, ISR_ROOTS)
    if missing:
        print(f"FAIL {a.fixed}: roots not found: {missing}")
        ok = False
    if "fw_isr_tick" not in seen or not any(f.startswith("fw_loop_q") or f.startswith("fw_ctl") for f in seen):
        print(f"FAIL {a.fixed}: the tick ISR does not reach the control step: graph broken")
        ok = False
    for f in bad:
        print(f"FAIL {a.fixed}: soft-float {f} on the ISR path: {path(parent, f)}")
        ok = False
    for f, i in indirect:
        print(f"FAIL {a.fixed}: indirect branch in {f} ({i}): cannot prove its targets")
        ok = False
    print(f"fixed image: {len(seen)} functions reachable from {', '.join(ISR_ROOTS)}; "
          f"soft-float helpers among them: {len(bad)}")

    # Positive control: the float step on the M3 must be seen calling soft-float helpers.
    cfuncs = disassemble(a.objdump, a.softfloat_control)
    _, cbad, _, cmissing, _ = soft_float_in(cfuncs, ["fw_loop_f32_step"])
    if cmissing or not any(f.startswith("__aeabi_f") for f in cbad):
        print(f"FAIL control: no soft-float found under fw_loop_f32_step in {a.softfloat_control}"
              f" (missing={cmissing}, found={cbad}): the checker is blind")
        ok = False
    else:
        print(f"control: fw_loop_f32_step on the M3 reaches {', '.join(cbad)}")

    # The F405 float build uses the FPU: no soft-float helpers from its ISRs either.
    ffuncs = disassemble(a.objdump, getattr(a, "float"))
    _, fbad, _, fmissing, fparent = soft_float_in(ffuncs, ISR_ROOTS)
    for f in fbad:
        print(f"FAIL {getattr(a, 'float')}: soft-float {f}: {path(fparent, f)}")
        ok = False
    if fmissing:
        print(f"FAIL {getattr(a, 'float')}: roots not found: {fmissing}")
        ok = False

    for elf in (a.fixed, getattr(a, "float")):
        heap = symbols(a.nm, elf) & HEAP
        if heap:
            print(f"FAIL {elf}: heap functions linked: {sorted(heap)}")
            ok = False
    print("no soft-float on the control path, no heap" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
