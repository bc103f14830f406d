#!/bin/sh
# core_needed.sh LIB — the shared libraries LIB (libpcanbnn_core.so) needs, one line: at most libc, libm, libgomp
# and the OpenCL loader (and the dynamic loader itself, for TLS; a sanitizer build, SAN_LD set, also the
# sanitizers' runtimes). Prints the list; exits non-zero, naming the others, when there are more. Used by
# cli_exports.sh and core_only.sh.
set -e
needed=$(objdump -p "$1" | awk '$1 == "NEEDED" {print $2}')
allow='lib(c|m|gomp|OpenCL)\.so\.[0-9]+|ld-linux[-a-z0-9_]*\.so\.[0-9]+'
[ -z "${SAN_LD:-}" ] || allow="$allow|lib(asan|ubsan|tsan|lsan)\.so\.[0-9]+"
extra=$(echo "$needed" | grep -vE "^($allow)\$" || true)
echo $needed
[ -z "$extra" ] || { echo "$1 needs more than libc, libm, libgomp, libOpenCL:" $extra >&2; exit 1; }
