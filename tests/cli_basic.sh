#!/bin/sh
# CLI basics: --version, --help, info, bad usage exit codes.
set -e
BUILD=${BUILD:-build}
P="$BUILD/pcanbnn"
"$P" --version | grep -q '^pcanbnn [0-9]*\.[0-9]*\.[0-9]*$'
"$P" --help | grep -q 'info'
out=$("$P" info)
echo "$out"
echo "$out" | grep -q 'kernel cache:'
echo "$out" | grep -q 'backends: host'
if [ -n "$(command -v clinfo)" ] && clinfo -l 2>/dev/null | grep -q 'Device'; then
    echo "$out" | grep -q 'OpenCL C'
    "$P" --backend opencl info | grep -q 'this context: opencl'
fi
"$P" --backend host info | grep -q 'this context: host'
set +e
"$P" no-such-command 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || { echo "unknown command exit code $rc, expected 2"; exit 1; }
"$P" --backend opencl --device no-such-device-xyz info > /dev/null 2> "$BUILD/tests/err.txt"; rc=$?
[ "$rc" -ne 0 ] || { echo "bad device accepted"; exit 1; }
grep -q 'no-such-device-xyz' "$BUILD/tests/err.txt" || { echo "error does not name the device"; exit 1; }
echo "cli basics ok"
