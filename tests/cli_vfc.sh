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
# --matches-out: the putative matches, read back by `pcanbnn vfc --matches`, give the same inliers
for mode in unique mutual ratio; do
    "$P" overlap "$a" "$b" --matching $mode --matches-out "$t/pm.txt" --json > "$t/o2.json"
    o2=$(sed -n 's/.*"overlap": \([0-9]*\).*/\1/p' "$t/o2.json")
    n2=$(sed -n 's/.*"putative": \([0-9]*\).*/\1/p' "$t/o2.json")
    grep -q "\"matching\": \"$mode\"" "$t/o2.json" || { echo "--matching $mode not reported"; cat "$t/o2.json"; exit 1; }
    [ "$(grep -vc '^#' "$t/pm.txt")" -eq "$n2" ] || { echo "$mode: matches file has not $n2 lines"; exit 1; }
    "$P" vfc --matches "$t/pm.txt" --json > "$t/v2.json"
    i2=$(sed -n 's/.*"inliers": \([0-9]*\).*/\1/p' "$t/v2.json")
    [ "$i2" = "$o2" ] || { echo "$mode: overlap $o2 but vfc on its matches file $i2"; cat "$t/v2.json"; exit 1; }
    eval "put_$mode=$n2"
done
# one-to-one rules keep a subset of the ratio test's matches
[ "$put_unique" -le "$put_ratio" ] && [ "$put_mutual" -le "$put_ratio" ] ||
    { echo "putative: unique $put_unique, mutual $put_mutual, ratio $put_ratio"; exit 1; }
set +e
"$P" overlap "$a" "$b" --matching best > /dev/null 2> "$t/err"; rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q 'matching' "$t/err" || { echo "--matching best: exit $rc"; cat "$t/err"; exit 1; }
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
