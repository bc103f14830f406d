#!/bin/sh
# Exports: every function the public header declares is exported and listed in tests/exports/*.txt, the shared
# library exports exactly the listed names (nothing else leaks), and the SONAME moves with the major version.
set -e
BUILD=${BUILD:-build}
so="$BUILD/libpcanbnn.so"
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
nm -D --defined-only "$so" | awk '$2 ~ /^[TDBRVWGSiu]$/ {print $3}' | sed 's/@.*//' | sort -u > "$t/actual"
cat tests/exports/*.txt | sed 's/#.*//; s/[[:space:]]//g' | grep -v '^$' | sort -u > "$t/expected"
# declared functions: "pcanbnn_name(" outside comments
sed 's|/\*.*\*/||g' include/pcanbnn.h | grep -v '^ *\*' | grep -v '^ */\*' | \
    grep -oE '\bpcanbnn_[a-z0-9_]+[[:space:]]*\(' | sed 's/[[:space:]]*(//' | sort -u > "$t/declared"
fail=0
if ! diff -u "$t/expected" "$t/actual"; then
    echo "exported symbols differ from tests/exports/*.txt (- listed, + exported)" >&2
    fail=1
fi
missing=$(comm -23 "$t/declared" "$t/expected")
if [ -n "$missing" ]; then
    echo "declared in include/pcanbnn.h but not in tests/exports/*.txt:" $missing >&2
    fail=1
fi
objdump -p "$so" | grep -q 'SONAME *libpcanbnn.so.0$' || { echo "SONAME is not libpcanbnn.so.0" >&2; fail=1; }
[ "$fail" -eq 0 ]
echo "$(wc -l < "$t/actual") exported symbols match the allow-list and the header"
