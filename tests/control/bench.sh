#!/usr/bin/env bash
# Instructions per control step under callgrind: the difference of two run lengths, so
# start-up and table set-up cancel out.
#   tests/control/bench.sh BENCH_CONTROL BENCH_WPILIB GAINS_JSON HZ
set -euo pipefail
bc=$1 bw=$2 gains=$3 hz=$4
n1=2000 n2=12000
die() { echo "bench-control: $*" >&2; exit 1; }
command -v valgrind >/dev/null || die "valgrind not installed (tools/deb-packages.txt)"

# instructions collected for one run of "$@"
count() {
    local out log
    out=$(mktemp) log=$(mktemp)
    if ! valgrind --tool=callgrind --callgrind-out-file="$out" "$@" >/dev/null 2>"$log"; then
        cat "$log" >&2; rm -f "$out" "$log"; die "run failed: $*"
    fi
    awk '/^summary:/ {print $2}' "$out"
    rm -f "$out" "$log"
}

per_step() { # prog args... (STEPS appended)
    local a b
    a=$(count "$@" $n1) b=$(count "$@" $n2)
    [ -n "$a" ] && [ -n "$b" ] || die "no callgrind summary for $*"
    awk -v a="$a" -v b="$b" -v n=$((n2 - n1)) 'BEGIN { printf "%.1f", (b - a) / n }'
}

f=$(per_step "$bc" float)
q=$(per_step "$bc" fixed)
w=$(per_step "$bw" "$gains" "$hz")
echo "bench: step_instructions_float $f instr"
echo "bench: step_instructions_fixed $q instr"
echo "bench: step_instructions_wpilib $w instr"
awk -v w="$w" -v f="$f" 'BEGIN {
    if (f <= 0 || w <= 0) { print "bench-control: bad counts" > "/dev/stderr"; exit 1 }
    printf "bench: step_instructions_ratio_vs_wpilib %.1f x\n", w / f }'
