#!/bin/sh
# cli_fuzz_replay.sh — every fuzz target (tests/fuzz/, mk/fuzz.mk) built without libFuzzer replays its seed
# corpus (committed tiny files, and the files the project's writers make: make_seeds) and every input a fuzz run
# found (tests/fuzz/regress/TARGET/): none may crash, and under `make SANITIZE=address,undefined test` none may
# trip a sanitizer.
set -eu
BUILD=${BUILD:-build}
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
"$BUILD/tests/fuzz/make_seeds" "$t/seeds"
n=0
for r in "$BUILD"/tests/fuzz/replay_*; do
    name=${r##*/replay_}
    base=${name%_crc}
    out=$(OMP_NUM_THREADS=1 TMPDIR="$t" "$r" "tests/fuzz/corpus/$base" "$t/seeds/$base" "tests/fuzz/regress/$name" 2>&1) || {
        echo "replay $name failed:"; echo "$out" | tail -n 20; exit 1; }
    echo "$name: $out"
    n=$((n + 1))
done
[ "$n" -ge 18 ] || { echo "expected 18 replay programs, found $n"; exit 1; }
echo "fuzz replay: $n targets"
