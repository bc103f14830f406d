#!/bin/sh
# The shared library exports exactly the symbols listed in tests/exports/*.txt (one name per line), and its
# SONAME moves with the major version.
set -e
BUILD=${BUILD:-build}
so="$BUILD/libpcanbnn.so"
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
nm -D --defined-only "$so" | awk '$2 ~ /^[TDBRVW]$/ {print $3}' | sed 's/@.*//' | sort -u > "$t/actual"
cat tests/exports/*.txt | sed 's/#.*//; s/[[:space:]]//g' | grep -v '^$' | sort -u > "$t/expected"
if ! diff -u "$t/expected" "$t/actual"; then
    echo "exported symbols differ from tests/exports/*.txt (- expected, + actual)" >&2
    exit 1
fi
objdump -p "$so" | grep -q 'SONAME *libpcanbnn.so.0$' || { echo "SONAME is not libpcanbnn.so.0" >&2; exit 1; }
echo "$(wc -l < "$t/actual") exported symbols match the allow-list"
