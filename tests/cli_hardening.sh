#!/bin/sh
# cli_hardening.sh — hostile inputs given to the release CLI as a new user would (issue 16, docs/hardening.md):
# each must end within seconds with exit status 1 (or 2 for usage) and a message naming the file and the reason.
# Before the fixes these hung (FIFO, /dev/zero), read gigabytes, or replaced a FIFO given as --out.
# Prints one line per case: "CASE | exit N | message" (the table in docs/hardening.md comes from it).
set -u
BUILD=${BUILD:-build}
P="$BUILD/pcanbnn"
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
"$BUILD/tests/fuzz/make_seeds" "$t/seeds" >/dev/null
mkfifo "$t/fifo" "$t/out.fifo"
# a PNG header claiming 20000 x 20000 pixels
printf '\211PNG\r\n\032\n\000\000\000\015IHDR\000\000N \000\000N \010\002\000\000\000\000\000\000\000' > "$t/huge.png"
cp "$t/huge.png" "$t/huge2.png"
bad=0
check() { # NAME WANT_RC WANT_TEXT -- command...
    name=$1; want_rc=$2; want=$3; shift 4
    start=$(date +%s)
    timeout 20 "$@" > "$t/out" 2> "$t/err"; rc=$?
    secs=$(( $(date +%s) - start ))
    msg=$(grep -v "^usage\|^  " "$t/err" | head -n 1 | sed "s|$t/||g; s|$t|DIR|g")
    echo "$name | exit $rc | ${secs} s | $msg"
    if [ "$rc" -ne "$want_rc" ] || ! grep -q -- "$want" "$t/err" || [ "$secs" -gt 10 ]; then
        echo "  FAIL: wanted exit $want_rc and '$want' within 10 s"; cat "$t/err"; bad=1
    fi
}
S="$t/seeds"
check "vfc --matches /dev/zero" 1 "not a regular file" -- "$P" vfc --matches /dev/zero
check "vfc --matches FIFO" 1 "is a FIFO" -- "$P" vfc --matches "$t/fifo"
check "map info --map FIFO" 1 "is a FIFO" -- "$P" map info --map "$t/fifo"
check "localize --map FIFO" 1 "is a FIFO" -- "$P" localize --map "$t/fifo" --features "$S/featfile/three-images.feat"
check "train --features FIFO" 1 "is a FIFO" -- "$P" train --features "$t/fifo" --out "$t/c.codec"
check "localize --codec /dev/zero" 1 "not a regular file" -- \
    "$P" localize --map "$S/map/bin8.map" --codec /dev/zero --features "$S/featfile/three-images.feat"
check "localize --images /dev/zero" 1 "not a regular file" -- \
    "$P" localize --map "$S/map/dcnn6.map" --images /dev/zero --model none
check "localize --poses /dev/zero" 1 "not a regular file" -- \
    "$P" localize --map "$S/map/dcnn6.map" --features "$S/featfile/three-images.feat" --poses /dev/zero
check "map remove --names /dev/zero" 1 "not a regular file" -- \
    "$P" map remove --map "$S/map/bin8.map" --names /dev/zero --out "$t/m2.map"
check "map build --codec /dev/zero" 1 "not a regular file" -- \
    "$P" map build --features "$S/featfile/three-images.feat" --method dcnn --codec /dev/zero --out "$t/m.map"
check "features --out FIFO" 1 "is a FIFO, not a regular file" -- \
    "$P" features --dataset "$t/none.csv" --model none --out "$t/out.fifo"
[ -p "$t/out.fifo" ] || { echo "  FAIL: the FIFO given as --out was replaced"; bad=1; }
check "features --out folder" 1 "is a folder" -- "$P" features --dataset "$t/none.csv" --model none --out "$t"
check "map build --out FIFO" 1 "is a FIFO" -- \
    "$P" map build --features "$S/featfile/three-images.feat" --method dcnn --out "$t/out.fifo"
check "train --out missing folder" 1 "no-such-folder" -- \
    "$P" train --features "$S/featfile/three-images.feat" --out "$t/no-such-folder/c.codec"
check "overlap 20000x20000 PNG" 1 "more than the limit" -- "$P" overlap "$t/huge.png" "$t/huge2.png"
# a map file with trailing bytes: the message gives the real size (it said "truncated: 0 bytes")
cp "$S/map/bin8.map" "$t/trail.map" && head -c 64 /dev/zero >> "$t/trail.map"
check "map info, 64 trailing bytes" 1 "trailing bytes" -- "$P" map info --map "$t/trail.map"
[ "$bad" -eq 0 ] || exit 1
echo "cli hardening ok"
