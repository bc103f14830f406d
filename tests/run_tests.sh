#!/bin/sh
# run_tests.sh — run every test program given, each under a time limit; print a summary line
# "tests: N passed, N failed" and exit non-zero if any failed. Shell tests (tests/*.sh other than this one)
# run too, with BUILD pointing at the build folder (with CORE_ONLY=1 only those that need no full library).
BUILD=${BUILD:-build}
TIMEOUT=${TEST_TIMEOUT:-900}
pass=0; fail=0; failed=""
for t in "$@"; do
    name=$(basename "$t")
    start=$(date +%s)
    if timeout "$TIMEOUT" "$t" > "$t.log" 2>&1; then
        pass=$((pass + 1)); status=ok
    else
        fail=$((fail + 1)); failed="$failed $name"; status=FAIL
    fi
    echo "  [$status] $name ($(( $(date +%s) - start )) s)"
    if [ "$status" = FAIL ]; then tail -n 40 "$t.log"; fi
done
for s in tests/cli_*.sh; do
    [ -f "$s" ] || continue
    name=$(basename "$s" .sh)
    # CORE_ONLY=1 (make test-core): the shell tests that need no full library
    if [ "${CORE_ONLY:-}" = 1 ]; then case "$name" in cli_layers) ;; *) continue ;; esac; fi
    start=$(date +%s)
    if BUILD="$BUILD" timeout "$TIMEOUT" sh "$s" > "$BUILD/tests/$name.log" 2>&1; then
        pass=$((pass + 1)); status=ok
    else
        fail=$((fail + 1)); failed="$failed $name"; status=FAIL
    fi
    echo "  [$status] $name ($(( $(date +%s) - start )) s)"
    if [ "$status" = FAIL ]; then tail -n 40 "$BUILD/tests/$name.log"; fi
done
echo "tests: $pass passed, $fail failed"
if [ "$fail" -ne 0 ]; then
    echo "failed:$failed"
    exit 1
fi
