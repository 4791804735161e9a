#!/bin/bash
# Runs through host_sim/with-vcan (see test_with_vcan.py): records what the VM gave it into
# files in the current directory, for the host-side test to check. Asserts nothing itself
# (except that each tool ran), so every verdict is made on the host from these files.
# Exit status 7 when every step ran, 1 otherwise.
set -u
repo=$(cd "$(dirname "$0")/../.." && pwd)
ok=1
step() { "$@" || { echo "guest step failed: $*" >&2; ok=0; }; }

printf '%s\0' "$@" >args.bin
{
    echo "cwd=$(pwd -P)"
    echo "home=${HOME-unset}"
    echo "lang=${LANG-unset}"
    echo "test_env=${WITH_VCAN_TEST_ENV-unset}"
    echo "pydontwrite=${PYTHONDONTWRITEBYTECODE-unset}"
    echo "ssh_auth_sock=${SSH_AUTH_SOCK-unset}"
    echo "makeflags=${MAKEFLAGS-unset}"
    echo "umask=$(umask)"
} >env.txt
step ip -details link show vcan0 >ip-details.txt
step ip link show lo >ip-lo.txt

# cansend -> candump. Keep sending until candump (-n 1) has one frame: it may not have bound
# its socket yet when the first one goes out.
candump -L -n 1 -T 20000 vcan0 >candump.txt &
dump=$!
for _ in $(seq 100); do
    cansend vcan0 12345678#DEADBEEF
    sleep 0.1
    kill -0 $dump 2>/dev/null || break
done
step wait $dump

# python-can on the same vcan0, each direction witnessed by can-utils.
step "$repo/build/venv/bin/python" "$repo/tests/vcan/guest_can.py" python-can.json

# A nested call must see vcan0 and run natively, not boot another VM, even when asked to.
step env WITH_VCAN=vm "$repo/host_sim/with-vcan" sh -c 'echo nested-ran' >nested.out 2>nested.err

echo "written in the guest" >from-guest.txt

echo "OUT 1"
echo "OUT 2 via /dev/stdout" >/dev/stdout # reopened, as tee and scripts do
seq 1 200000
echo "OUT END"
echo "ERR 1" >&2
echo "ERR 2 via /dev/stderr" >/dev/stderr
# Left behind holding stdout/stderr: the VM must still end (it stops what CMD leaves).
sleep 100000 &
[ $ok = 1 ] && exit 7
exit 1
