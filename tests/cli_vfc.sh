#!/bin/sh
# `pcanbnn overlap` and `pcanbnn vfc`: inlier count and drawing for two views of the campus, JSON output, matches
# files with errors naming the file and line, a missing image named in the error.
set -e
BUILD=${BUILD:-build}
P="$BUILD/pcanbnn"
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
"$P" --quiet synth --out "$t/ds" --preset small > /dev/null
a="$t/ds/images/t0_00000.png"
b="$t/ds/images/t0_00001.png"
"$P" overlap "$a" "$b" --draw "$t/m.png" | tee "$t/out"
[ -s "$t/m.png" ] || { echo "no drawing"; exit 1; }
"$P" overlap "$a" "$b" --json > "$t/o.json"
o=$(sed -n 's/.*"overlap": \([0-9]*\).*/\1/p' "$t/o.json")
[ -n "$o" ] && [ "$o" -ge 50 ] || { echo "consecutive views: overlap '$o', expected >= 50"; cat "$t/o.json"; exit 1; }
for v in ransac none; do "$P" overlap "$a" "$b" --verify $v --json | grep -q '"overlap"'; done
set +e
"$P" overlap "$a" "$t/missing.png" > /dev/null 2> "$t/err"; rc=$?
set -e
[ "$rc" -ne 0 ] && grep -q 'missing.png' "$t/err" || { echo "missing image: exit $rc"; cat "$t/err"; exit 1; }
# vfc on given matches: a translation with a few gross outliers
awk 'BEGIN { srand(3); for (i = 0; i < 60; i++) { x = rand() * 600; y = rand() * 400;
     if (i % 10 == 0) print x, y, rand() * 600, rand() * 400; else print x, y, x + 12, y - 7 } }' > "$t/m.txt"
for m in sparse full fast; do
    "$P" vfc --matches "$t/m.txt" --method $m --json > "$t/v.json"
    n=$(sed -n 's/.*"inliers": \([0-9]*\).*/\1/p' "$t/v.json")
    [ "$n" -ge 50 ] && [ "$n" -le 56 ] || { echo "vfc $m: $n inliers, expected 54 +- 2"; cat "$t/v.json"; exit 1; }
done
printf '1 2 3 4\n5 6 seven 8\n' > "$t/bad.txt"
set +e
"$P" vfc --matches "$t/bad.txt" > /dev/null 2> "$t/err"; rc=$?
set -e
[ "$rc" -ne 0 ] && grep -q 'bad.txt:2' "$t/err" || { echo "bad matches file: exit $rc"; cat "$t/err"; exit 1; }
echo "cli vfc ok"
