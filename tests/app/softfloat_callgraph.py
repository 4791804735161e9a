"""Proves the fixed-point build's ISR call graph has no soft-float on an FPU-less Cortex-M3.

Usage: softfloat_callgraph.py OBJDUMP OBJ...   (objects built with -ffunction-sections)
Builds the call graph from `objdump -dr` call/branch relocations, walks it from
fw_isr_tick and fw_isr_can_rx, and fails naming the path to any __aeabi_f*/__aeabi_d*
(or libgcc float helper) it reaches. Exit 0 when clean, 1 when not, 2 on bad use.
"""
import re
import subprocess
import sys

ROOTS = ("fw_isr_tick", "fw_isr_can_rx")
FLOAT = re.compile(r"^__(aeabi_[fd]|aeabi_[iul]+2[fd]|aeabi_[fd]2|(add|sub|mul|div|neg|cmp|fix|float|extend|trunc)[sd]f)")
FUNC = re.compile(r"^[0-9a-f]+ <([^>]+)>:$")
CALL = re.compile(r"R_ARM_(THM_CALL|THM_JUMP24|THM_JUMP19|CALL|JUMP24)\s+(\S+)")


def main(argv):
    if len(argv) < 3:
        print("usage: softfloat_callgraph.py OBJDUMP OBJ...", file=sys.stderr)
        return 2
    graph = {}
    for obj in argv[2:]:
        out = subprocess.run([argv[1], "-dr", obj], check=True, capture_output=True,
                             text=True).stdout
        fn = None
        for line in out.splitlines():
            m = FUNC.match(line.strip())
            if m:
                fn = m.group(1)
                graph.setdefault(fn, set())
                continue
            m = CALL.search(line)
            if m and fn:
                target = m.group(2).split("+")[0]
                if target.startswith(".text."):  # section-relative call to a static function
                    target = target[len(".text."):]
                graph[fn].add(target)
    missing = [r for r in ROOTS if r not in graph]
    if missing:
        print(f"softfloat: entry points not found: {', '.join(missing)}", file=sys.stderr)
        return 1
    bad = []
    seen = {}
    stack = [(r, None) for r in ROOTS]
    while stack:
        fn, parent = stack.pop()
        if fn in seen:
            continue
        seen[fn] = parent
        if FLOAT.match(fn):
            path, p = [fn], parent
            while p:
                path.append(p)
                p = seen[p]
            bad.append(" <- ".join(path))
            continue
        for callee in graph.get(fn, ()):
            stack.append((callee, fn))
    for b in bad:
        print(f"softfloat: ISR reaches {b}", file=sys.stderr)
    print(f"softfloat: {len(seen)} functions reachable from the ISRs, "
          f"{len(bad)} soft-float calls")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
