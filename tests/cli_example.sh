#!/bin/sh
# The portable fixture and the localize example: make_fixture writes a fixture, check_fixture verifies it with
# the core alone, and examples/localize (shared and static builds) must rank each query as expected.txt says,
# on the host backend and on the default (AUTO) one; bad input must fail with one line naming file and line.
# examples/quickstart (the README's "Using the library" program) must find each map image of the fixture's
# feature file at rank 1 with score 0, and the README's C block must still be its code.
set -e
BUILD=${BUILD:-build}
MAKE_FIXTURE="$BUILD/tests/portable/make_fixture"
CHECK_FIXTURE="$BUILD/tests/portable/check_fixture"
LOCALIZE="$BUILD/examples/localize"
LOCALIZE_STATIC="$BUILD/examples/localize-static"
QUICKSTART="$BUILD/examples/quickstart"
QUICKSTART_STATIC="$BUILD/examples/quickstart-static"
ROOT=$(cd "$(dirname "$0")/.." && pwd)
for b in "$MAKE_FIXTURE" "$CHECK_FIXTURE" "$LOCALIZE" "$LOCALIZE_STATIC" "$QUICKSTART" "$QUICKSTART_STATIC"; do
    [ -x "$b" ] || { echo "missing $b (make tests examples)"; exit 1; }
done

T=$(mktemp -d "${TMPDIR:-/tmp}/pcanbnn-cli-example-XXXXXX")
trap 'rm -rf "$T"' EXIT
FX="$T/fx"
fail() { echo "FAIL: $*"; exit 1; }

"$MAKE_FIXTURE" "$FX"
"$CHECK_FIXTURE" "$FX"

# "IMAGE:SCORE ..." of expected.txt's top line for query $1, and of a localize output file $2
want_top() { awk -v q="$1" '$1 == "top" && $2 == q { for (i = 3; i <= NF; i++) printf "%s ", $i }' "$FX/expected.txt"; }
got_top() { awk '!/^#/ { printf "%s:%s ", $2, $7 }' "$1"; }
n_queries=$(awk '$1 == "fixture" { for (i = 2; i < NF; i++) if ($i == "queries") print $(i + 1) }' "$FX/expected.txt")
[ "${n_queries:-0}" -ge 1 ] || fail "no query count in expected.txt"

q=0
while [ "$q" -lt "$n_queries" ]; do
    for bin in "$LOCALIZE" "$LOCALIZE_STATIC"; do
        "$bin" "$FX/fixture.map" "$FX/query_$q.txt" --host > "$T/out.txt"
        [ "$(got_top "$T/out.txt")" = "$(want_top "$q")" ] ||
            fail "$bin query $q: got '$(got_top "$T/out.txt")', expected '$(want_top "$q")'"
        # ranks run 1..k in order
        awk '!/^#/ && $1 != ++r { exit 1 }' "$T/out.txt" || fail "$bin query $q: ranks out of order"
    done
    q=$((q + 1))
done
# the static build prints the very same text
"$LOCALIZE" "$FX/fixture.map" "$FX/query_0.txt" --host > "$T/a.txt"
"$LOCALIZE_STATIC" "$FX/fixture.map" "$FX/query_0.txt" --host > "$T/b.txt"
cmp -s "$T/a.txt" "$T/b.txt" || fail "shared and static builds print different text"

# default backend (OpenCL when a device works), descriptors from standard input, -k 3
"$LOCALIZE" "$FX/fixture.map" -k 3 < "$FX/query_1.txt" > "$T/out.txt" 2> "$T/err.txt"
want3=$(want_top 1 | awk '{ print $1, $2, $3 }')
got3=$(got_top "$T/out.txt" | awk '{ print $1, $2, $3 }')
[ "$got3" = "$want3" ] || fail "AUTO backend from stdin, -k 3: got '$got3', expected '$want3'"
"$LOCALIZE" "$FX/fixture.map" - --host -k 3 < "$FX/query_1.txt" > "$T/b.txt"
cmp -s "$T/out.txt" "$T/b.txt" || fail "'-' and no argument read standard input differently"

# errors: non-zero exit, one line on stderr, naming what is wrong
expect_error() { # expect_error PATTERN COMMAND...
    pattern=$1
    shift
    set +e
    "$@" > "$T/out.txt" 2> "$T/err.txt"
    rc=$?
    set -e
    [ "$rc" -ne 0 ] || fail "accepted: $*"
    [ "$(wc -l < "$T/err.txt")" -eq 1 ] || fail "not one line for '$*': $(cat "$T/err.txt")"
    grep -q -- "$pattern" "$T/err.txt" || fail "'$*': message '$(cat "$T/err.txt")' lacks '$pattern'"
    echo "error ok: $(cat "$T/err.txt")"
}
expect_error "$T/no-such.map" "$LOCALIZE" "$T/no-such.map" "$FX/query_0.txt" --host
expect_error "$T/no-such.txt" "$LOCALIZE" "$FX/fixture.map" "$T/no-such.txt" --host
expect_error "not a pcanbnn map" "$LOCALIZE" "$FX/fixture.codec" "$FX/query_0.txt" --host
# line 5 of the query file (after its two comment lines) gets a word among the numbers
awk 'NR == 5 { $7 = "abc" } { print }' "$FX/query_0.txt" > "$T/bad_word.txt"
expect_error "bad_word.txt:5: value 7: expected a number, got 'abc'" "$LOCALIZE" "$FX/fixture.map" "$T/bad_word.txt" --host
# line 4 loses its last value: the codec takes 256 per part
awk 'NR == 4 { NF = NF - 1 } { print }' "$FX/query_0.txt" > "$T/short.txt"
expect_error "short.txt:4: 255 values, the map's codec takes 256" "$LOCALIZE" "$FX/fixture.map" "$T/short.txt" --host
printf '# nothing but a comment\n\n' > "$T/empty.txt"
expect_error "empty.txt: no descriptors" "$LOCALIZE" "$FX/fixture.map" "$T/empty.txt" --host
expect_error "<stdin>:1: 3 values" sh -c "printf '1 2 3\n' | '$LOCALIZE' '$FX/fixture.map' --host"
set +e
"$LOCALIZE" > /dev/null 2>&1; rc=$?
set -e
[ "$rc" -eq 2 ] || fail "no arguments: exit $rc, expected 2"
expect_error "-k" "$LOCALIZE" "$FX/fixture.map" -k 0

# ---- quickstart: the README's program ----
# the README's block = the file's lines between its markers, less their 4 spaces of indent
awk '/^## Using the library/ { s = 1 } s && /^```c$/ { b = 1; next } b && /^```$/ { exit } b' "$ROOT/README.md" \
    > "$T/readme_block.c"
awk '/README end/ { b = 0 } b { sub(/^    /, ""); print } /README begin/ { b = 1 }' "$ROOT/examples/quickstart.c" \
    > "$T/file_block.c"
[ -s "$T/file_block.c" ] || fail "examples/quickstart.c has no README begin/end markers"
cmp -s "$T/readme_block.c" "$T/file_block.c" ||
    fail "README.md's 'Using the library' block is not examples/quickstart.c's code: $(diff "$T/readme_block.c" "$T/file_block.c" | head -5)"
for frame in 0 17 123 199; do
    for bin in "$QUICKSTART" "$QUICKSTART_STATIC"; do
        "$bin" "$FX/fixture.map" "$FX/fixture.codec" "$FX/fixture.feat" "$frame" > "$T/out.txt" 2> "$T/err.txt" ||
            fail "$bin frame $frame: $(cat "$T/err.txt")"
        [ "$(wc -l < "$T/out.txt")" -eq 5 ] || fail "$bin frame $frame: not 5 places: $(cat "$T/out.txt")"
        # a map image's own parts are in its class: distance 0, alone at rank 1
        first=$(head -n 1 "$T/out.txt")
        case "$first" in
        "#1: image $frame at ("*"), score 0") ;;
        *) fail "$bin frame $frame: first line '$first'" ;;
        esac
        awk -F'score ' 'NR > 1 && $2 <= 0 { exit 1 }' "$T/out.txt" || fail "$bin frame $frame: a second place at score 0"
    done
done
expect_error "$T/no-such.map" "$QUICKSTART" "$T/no-such.map" "$FX/fixture.codec" "$FX/fixture.feat" 0
expect_error "not a pcanbnn codec" "$QUICKSTART" "$FX/fixture.map" "$FX/fixture.map" "$FX/fixture.feat" 0
expect_error "fixture.feat: frame 200, the file has 200" "$QUICKSTART" "$FX/fixture.map" "$FX/fixture.codec" \
    "$FX/fixture.feat" 200
for args in "" "a b c" "$FX/fixture.map $FX/fixture.codec $FX/fixture.feat x"; do
    set +e
    # shellcheck disable=SC2086
    "$QUICKSTART" $args > /dev/null 2>&1; rc=$?
    set -e
    [ "$rc" -eq 2 ] || fail "quickstart '$args': exit $rc, expected 2"
done
echo "cli example ok"
