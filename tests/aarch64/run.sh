#!/bin/sh
# run.sh — the aarch64 tier (called by `make test-aarch64`, see mk/aarch64.mk): every core test of $XBUILD under
# qemu on each CPU of $CPUS, then the cross-machine check. Prints "aarch64 tests: N passed, N failed" and exits
# non-zero on any failure.
#   BUILD   this machine's build (x86-64): tests/portable/make_fixture, check_fixture, examples/localize
#   XBUILD  the aarch64 build: tests/*, tests/portable/check_fixture, examples/localize(-static); ext/ holds the
#           arm64 cmocka library (tools/deps.sh)
BUILD=${BUILD:-build}
XBUILD=${XBUILD:-build-aarch64}
CPUS=${CPUS:-cortex-a53 max}
QEMU=${QEMU:-qemu-aarch64}
SYSROOT=${SYSROOT:-/usr/aarch64-linux-gnu}
LIBDIR=${LIBDIR:-$XBUILD/ext/usr/lib/aarch64-linux-gnu}
TIMEOUT=${TEST_TIMEOUT:-900}
pass=0; fail=0; failed=""
# The guest takes libc from the sysroot (the same build as the sysroot's dynamic loader) and cmocka from the
# arm64 package that deps.sh unpacked into LIBDIR.
GUEST_LIBS="$SYSROOT/lib:$(cd "$LIBDIR" && pwd)"
qrun() { cpu=$1; shift; timeout "$TIMEOUT" "$QEMU" -L "$SYSROOT" -cpu "$cpu" -E LD_LIBRARY_PATH="$GUEST_LIBS" \
    -E OMP_NUM_THREADS=2 "$@"; }
record() { # name status start
    if [ "$2" = ok ]; then pass=$((pass + 1)); else fail=$((fail + 1)); failed="$failed $1"; fi
    echo "  [$2] $1 ($(( $(date +%s) - $3 )) s)"
}
file "$XBUILD/tests/test_core" 2>/dev/null | grep -q aarch64 || { echo "run.sh: $XBUILD/tests/test_core is not an aarch64 binary" >&2; exit 1; }
mkdir -p "$XBUILD/logs"
for cpu in $CPUS; do
    for t in $TESTS; do
        [ -x "$XBUILD/tests/$t" ] || continue
        start=$(date +%s)
        if qrun "$cpu" "$XBUILD/tests/$t" > "$XBUILD/logs/$t-$cpu.log" 2>&1; then st=ok; else st=FAIL; fi
        record "$t ($cpu)" $st "$start"
        [ "$st" = ok ] || tail -n 30 "$XBUILD/logs/$t-$cpu.log"
    done
done

# Cross-machine check: files made by this machine's build, read on aarch64.
fx="$XBUILD/fixture"
rm -rf "$fx"
start=$(date +%s)
if "$BUILD/tests/portable/make_fixture" "$fx" > "$XBUILD/logs/make_fixture.log" 2>&1 &&
   "$BUILD/tests/portable/check_fixture" "$fx" > "$XBUILD/logs/check_fixture-native.log" 2>&1; then st=ok; else st=FAIL; fi
record "fixture made and checked on $(uname -m)" $st "$start"
[ "$st" = ok ] || tail -n 30 "$XBUILD/logs/make_fixture.log" "$XBUILD/logs/check_fixture-native.log"
for q in "$fx"/query_*.txt; do
    [ -f "$q" ] || continue
    n=$(basename "$q" .txt)
    "$BUILD/examples/localize" --host "$fx/fixture.map" "$q" > "$XBUILD/logs/$n-native.out" 2>&1 || echo "native localize failed on $q" >> "$XBUILD/logs/$n-native.out"
done
for cpu in $CPUS; do
    start=$(date +%s)
    if qrun "$cpu" "$XBUILD/tests/portable/check_fixture" "$fx" > "$XBUILD/logs/check_fixture-$cpu.log" 2>&1; then st=ok; else st=FAIL; fi
    record "x86-made files: codes and top-k on aarch64 ($cpu)" $st "$start"
    [ "$st" = ok ] || tail -n 30 "$XBUILD/logs/check_fixture-$cpu.log"
    for ex in localize localize-static; do
        start=$(date +%s); st=ok; nq=0
        for q in "$fx"/query_*.txt; do
            [ -f "$q" ] || continue
            n=$(basename "$q" .txt); nq=$((nq + 1))
            qrun "$cpu" "$XBUILD/examples/$ex" "$fx/fixture.map" "$q" > "$XBUILD/logs/$n-$ex-$cpu.out" 2>&1 || st=FAIL
            cmp -s "$XBUILD/logs/$n-native.out" "$XBUILD/logs/$n-$ex-$cpu.out" || {
                st=FAIL; diff "$XBUILD/logs/$n-native.out" "$XBUILD/logs/$n-$ex-$cpu.out" | head -10; }
        done
        [ "$nq" -gt 0 ] || st=FAIL
        record "example $ex on aarch64 ($cpu): $nq frames, same ranking as $(uname -m)" $st "$start"
    done
done
echo "aarch64 tests: $pass passed, $fail failed"
if [ "$fail" -ne 0 ]; then
    echo "failed:$failed"
    exit 1
fi
