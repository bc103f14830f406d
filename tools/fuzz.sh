#!/bin/sh
# fuzz.sh SECONDS TARGET... — run each libFuzzer target (FUZZ_BUILD/fuzz_TARGET, see mk/fuzz.mk) for SECONDS on
# its seed corpus (tests/fuzz/corpus/BASE, the writers' seeds in FUZZ_BUILD/seeds/BASE, tests/fuzz/regress/TARGET),
# one after another. A crash, leak, timeout (10 s per input) or OOM (2 GiB) fails the run: the input is kept in
# FUZZ_BUILD/artifacts/ and the script exits 1 after the other targets. Prints one summary line per target with
# the executions libFuzzer reports ("TARGET: N runs in S s").
set -u
secs=${1:?usage: fuzz.sh SECONDS TARGET...}
shift
FB=${FUZZ_BUILD:-build-fuzz}
B=${BUILD:-build}
rm -rf "$FB/seeds"
"$B/tests/fuzz/make_seeds" "$FB/seeds" || exit 1
mkdir -p "$FB/artifacts" "$FB/logs"
fail=""
summary=""
for t in "$@"; do
    base=${t%_crc}
    work="$FB/corpus/$t"
    mkdir -p "$work"
    log="$FB/logs/$t.log"
    # libFuzzer: the first folder collects new inputs, the others (those that exist) are only read
    dirs=""
    for d in "tests/fuzz/corpus/$base" "$FB/seeds/$base" "tests/fuzz/regress/$t"; do [ -d "$d" ] && dirs="$dirs $d"; done
    ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1" UBSAN_OPTIONS="print_stacktrace=1" OMP_NUM_THREADS=1 \
    nice -n 10 "$FB/fuzz_$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
        -print_final_stats=1 -artifact_prefix="$FB/artifacts/$t-" \
        "$work" $dirs > "$log" 2>&1
    rc=$?
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    line="$t: ${runs:-?} runs in $secs s"
    if [ $rc -ne 0 ]; then
        line="$line: FAILED (exit $rc, see $log)"
        fail="$fail $t"
        grep -E "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|SUMMARY" "$log" | head -n 5
    fi
    echo "$line"
    summary="$summary$line
"
done
printf '%s' "$summary" > "$FB/summary.txt"
if [ -n "$fail" ]; then
    echo "fuzz: failed:$fail (inputs in $FB/artifacts/; add each to tests/fuzz/regress/TARGET/ once fixed)"
    exit 1
fi
echo "fuzz: $# targets, no crash, leak, timeout or OOM"
