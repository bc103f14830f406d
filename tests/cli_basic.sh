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
    # the kernel knobs in use, and a smoke tune (every stage, nothing written) into a private cache
    cache=$(mktemp -d)
    info=$(XDG_CACHE_HOME="$cache" "$P" --backend opencl info)
    echo "$info" | grep -q '^  dense.wide: mr=[0-9]* nr=[0-9]* vw=[0-9]* kc=[0-9]* ppi=[0-9]* pack=[01] (rule)$'
    echo "$info" | grep -q '^  project: mr=[0-9]* nr=[0-9]* vw=[0-9]* (rule)$'
    PCANBNN_DENSE_KNOBS="mr=4 nr=16 vw=8" XDG_CACHE_HOME="$cache" "$P" --backend opencl info |
        grep -q 'dense.wide: mr=4 nr=16 vw=8 .*(PCANBNN_DENSE_KNOBS)'
    XDG_CACHE_HOME="$cache" "$P" --backend opencl tune --smoke --json > "$BUILD/tests/tune.json" 2>/dev/null
    grep -q '"effort": "smoke"' "$BUILD/tests/tune.json"
    grep -q '"class": "project", "knobs": "mr=' "$BUILD/tests/tune.json"
    if ls "$cache"/pcanbnn/tune-* > /dev/null 2>&1; then echo "tune --smoke wrote a tune file"; exit 1; fi
    PCANBNN_DENSE_KNOBS="mr=99" XDG_CACHE_HOME="$cache" "$P" --backend opencl info 2>&1 |
        grep -q "kernel knobs: PCANBNN_DENSE_KNOBS='mr=99': mr must be"
    rm -rf "$cache"
fi
"$P" --backend host tune > /dev/null 2> "$BUILD/tests/err.txt" && { echo "tune on the host backend succeeded"; exit 1; }
grep -q 'no OpenCL device' "$BUILD/tests/err.txt"
"$P" --backend host info | grep -q 'this context: host'
set +e
"$P" no-such-command 2>/dev/null; rc=$?
[ "$rc" -eq 2 ] || { echo "unknown command exit code $rc, expected 2"; exit 1; }
"$P" --backend opencl --device no-such-device-xyz info > /dev/null 2> "$BUILD/tests/err.txt"; rc=$?
[ "$rc" -ne 0 ] || { echo "bad device accepted"; exit 1; }
grep -q 'no-such-device-xyz' "$BUILD/tests/err.txt" || { echo "error does not name the device"; exit 1; }
echo "cli basics ok"
