#!/bin/sh
# core_only.sh — `make core` needs only a C toolchain (run by .ci/run). In a fresh build folder: the core builds
# without the full library's package flags (no config.mk is written, so deps.sh never installs the vision
# stack), no compiled file of the core, its tests or its examples includes a header of OpenCV, Eigen, FLANN or a
# BLAS (the compiler's own dependency lists, .d files, name every header it read), nothing links them, and
# libpcanbnn_core.so needs at most libc, libm, libgomp and libOpenCL (tests/core_needed.sh).
set -eu
B=${CORE_BUILD:-build-coreonly}
rm -rf "$B"
make --no-print-directory BUILD="$B" core
fail=0
[ ! -e "$B/config.mk" ] || { echo "core_only: $B/config.mk was written: make core read the full library's flags" >&2; fail=1; }
n=$(find "$B/obj" -name '*.d' | wc -l)
bad=$(find "$B/obj" -name '*.d' -exec cat {} + | tr ' \\' '\n\n' | grep -E '(opencv|eigen3|/flann/|openblas|cblas|lapack)' | sort -u || true)
[ -z "$bad" ] || { echo "core_only: the core read headers of the vision stack:" $bad >&2; fail=1; }
find src/core src/capi src/host src/cl src/encode src/index src/search src/dataset src/features -name '*.cpp' | grep . &&
    { echo "core_only: C++ sources in the core's folders" >&2; fail=1; }
needed=$(sh tests/core_needed.sh "$B/libpcanbnn_core.so") || fail=1
for x in "$B"/examples/*-static; do
    file "$x" | grep -q 'statically linked' || { echo "core_only: $x is not statically linked" >&2; fail=1; }
done
[ "$fail" -eq 0 ]
echo "core_only: $n compiled files, none read a vision-stack header; libpcanbnn_core.so needs: $needed;" \
     "$(ls -L -s -h "$B/libpcanbnn_core.so" | cut -d' ' -f1) on disk"
