#!/bin/sh
# `pcanbnn eval`: usage and exit codes, then a tiny run on the small synthetic preset that prints the summary
# table and writes the report folder (the model is models/efficientnet-lite0 when `make model` made it; without
# it the methods are reported as skipped and the run still succeeds).
set -e
BUILD=${BUILD:-build}
P="$BUILD/pcanbnn"
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
"$P" eval --help | grep -q -- '--dataset DIR'
set +e
"$P" eval > /dev/null 2>&1; rc=$?
[ "$rc" -eq 2 ] || { echo "eval without arguments: exit code $rc, expected 2"; exit 1; }
"$P" eval --dataset x --out y --tasks abc > /dev/null 2> "$t/err"; rc=$?
[ "$rc" -eq 2 ] && grep -q -- '--tasks' "$t/err" || { echo "bad --tasks: exit $rc"; cat "$t/err"; exit 1; }
"$P" eval --dataset x --out y --l2 sideways > /dev/null 2> "$t/err"; rc=$?
[ "$rc" -eq 2 ] && grep -q -- "--l2 must be.*sideways" "$t/err" || { echo "bad --l2: exit $rc"; cat "$t/err"; exit 1; }
"$P" eval --dataset "$t/none" --out "$t/rep0" > /dev/null 2> "$t/err"; rc=$?
[ "$rc" -eq 1 ] && grep -q "$t/none" "$t/err" || { echo "missing data set: exit $rc"; cat "$t/err"; exit 1; }
set -e
"$P" --quiet synth --out "$t/ds" --preset small > /dev/null
"$P" --quiet eval --dataset "$t/ds" --out "$t/rep" --methods dcnn,bin12 --tasks 30 --candidates 20 --per-band 10 \
    --montage 2 > "$t/out"
cat "$t/out"
grep -q '^band ' "$t/out"
grep -q '^chance ' "$t/out"
grep -q 'report: ' "$t/out"
grep -q '^| PCA | .*before PCA, projections after' "$t/rep/report.md" || { echo "report.md: no PCA setting line"; exit 1; }
for f in report.md curves.csv curves.json tasks.csv band_0-20.png band_NO.png overlap_vs_rank.png montage.png \
         overlap_vs_true.png; do
    [ -s "$t/rep/$f" ] || { echo "missing $f"; exit 1; }
done
if [ -f models/efficientnet-lite0/manifest ]; then
    grep -q '^dcnn ' "$t/out"
    grep -q '^bin12 ' "$t/out"
fi
echo "cli eval ok"
