#!/bin/sh
# x86_levels.sh — the default (portable) x86-64 build on CPUs below this one (run by .ci/run after `make`):
#  1. the core's tests with each host dispatch level this CPU supports forced (PCANBNN_HOST_ISA), so an AVX-512
#     machine also runs its AVX2 and portable paths end to end;
#  2. under qemu-x86_64 -cpu Nehalem (SSE4.2, no AVX at all): the dispatch test, the cross-machine fixture check
#     and the static example give the same answers as natively — no illegal instruction anywhere in the default
#     build's core.
set -u
BUILD=${BUILD:-build}
QEMU=${QEMU_X86:-qemu-x86_64}
OLD_CPU=${OLD_CPU:-Nehalem}
pass=0; fail=0; failed=""
record() { if [ "$2" = ok ]; then pass=$((pass + 1)); else fail=$((fail + 1)); failed="$failed $1"; fi
           echo "  [$2] $1 ($(( $(date +%s) - $3 )) s)"; }
# the levels up to the best one the library itself chose for this CPU (its own checks, not a second copy here)
best=$("$BUILD/pcanbnn" info | sed -n 's/^host kernels: \([a-z0-9]*\).*/\1/p')
case "$best" in
avx512) levels="portable avx2 avx512" ;; avx2) levels="portable avx2" ;; portable) levels="portable" ;;
*) echo "x86_levels: '$BUILD/pcanbnn info' names no x86 host level (got '$best')" >&2; exit 1 ;;
esac
mkdir -p "$BUILD/logs"
for lv in $levels; do
    for t in test_host_dispatch test_dense test_project test_hamming test_search test_map; do
        [ -x "$BUILD/tests/$t" ] || continue
        start=$(date +%s)
        if PCANBNN_HOST_ISA=$lv timeout 900 "$BUILD/tests/$t" > "$BUILD/logs/$t-$lv.log" 2>&1; then st=ok; else st=FAIL; fi
        record "$t (PCANBNN_HOST_ISA=$lv)" $st "$start"
        [ "$st" = ok ] || tail -n 30 "$BUILD/logs/$t-$lv.log"
    done
done
if command -v "$QEMU" >/dev/null 2>&1; then
    fx=$(mktemp -d)
    trap 'rm -rf "$fx"' EXIT
    mkdir -p "$fx/no-icds"
    "$BUILD/tests/portable/make_fixture" "$fx/fx" > "$BUILD/logs/fixture-old-cpu.log" 2>&1 || echo "make_fixture failed" >&2
    for t in tests/test_host_dispatch tests/portable/check_fixture; do
        [ -x "$BUILD/$t" ] || continue
        arg=""; [ "$t" = tests/portable/check_fixture ] && arg="$fx/fx"
        start=$(date +%s)
        # no OpenCL platform under emulation (OCL_ICD_VENDORS: an empty vendor folder): the host paths are the point,
        # and PoCL compiling kernels under qemu only costs minutes
        if OCL_ICD_VENDORS="$fx/no-icds" timeout 1200 "$QEMU" -cpu "$OLD_CPU" "$BUILD/$t" $arg > "$BUILD/logs/$(basename "$t")-$OLD_CPU.log" 2>&1
        then st=ok; else st=FAIL; fi
        record "$(basename "$t") under qemu -cpu $OLD_CPU" $st "$start"
        [ "$st" = ok ] || tail -n 30 "$BUILD/logs/$(basename "$t")-$OLD_CPU.log"
    done
    start=$(date +%s); st=ok; nq=0
    for q in "$fx"/fx/query_*.txt; do
        [ -f "$q" ] || continue
        nq=$((nq + 1))
        "$BUILD/examples/localize" --host "$fx/fx/fixture.map" "$q" > "$fx/native.out" 2>&1 || st=FAIL
        timeout 600 "$QEMU" -cpu "$OLD_CPU" "$BUILD/examples/localize-static" "$fx/fx/fixture.map" "$q" > "$fx/old.out" 2>&1 || st=FAIL
        cmp -s "$fx/native.out" "$fx/old.out" || { st=FAIL; diff "$fx/native.out" "$fx/old.out" | head; }
    done
    [ "$nq" -gt 0 ] || st=FAIL
    record "static example under qemu -cpu $OLD_CPU: $nq frames, same ranking" $st "$start"
else
    echo "x86_levels: $QEMU not found (make deps CROSS=aarch64-linux-gnu- installs qemu-user)" >&2
    fail=$((fail + 1)); failed="$failed qemu"
fi
echo "x86 levels: $pass passed, $fail failed"
[ "$fail" -eq 0 ] || { echo "failed:$failed"; exit 1; }
