#!/bin/sh
# The public header compiles alone as strict C99 and as C++, with every warning an error.
set -e
BUILD=${BUILD:-build}
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
printf '#include "pcanbnn.h"\nint main(void) { return pcanbnn_version_number() == PCANBNN_VERSION_NUMBER ? 0 : 1; }\n' > "$t/h.c"
${CC:-gcc} -std=c99 -pedantic -Werror -Wall -Wextra -Iinclude -c "$t/h.c" -o "$t/h.o"
cp "$t/h.c" "$t/h.cpp"
${CXX:-g++} -std=c++11 -pedantic -Werror -Wall -Wextra -Iinclude -c "$t/h.cpp" -o "$t/h2.o"
# and a program linked against the shared library reports the same version
${CC:-gcc} -std=c99 $SAN_LD "$t/h.c" -Iinclude -L"$BUILD" -lpcanbnn -Wl,-rpath,"$PWD/$BUILD" -o "$t/h"
"$t/h"
echo "header ok"
