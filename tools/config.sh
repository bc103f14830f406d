#!/bin/sh
# config.sh — write the package flags as make variables, after deps.sh has run.
#   config.sh core   the core's flags (C toolchain only): OpenCL when its headers and loader are there (else the
#                    core is built host-only and says so), cmocka for the tests. CROSS=<prefix> for cross builds.
#   config.sh full   the full library's: OpenCV (only the modules we use; the full opencv4 .pc pulls in every
#                    contrib module), Eigen, FLANN (header-only; its .pc drags in HDF5 and MPI, which we do not
#                    need; it wants lz4), OpenBLAS for the benchmarks.
set -e
mode=${1:-full}
if [ "$mode" = core ]; then
    cc=${CC:-${CROSS:-}gcc}
    ocl_c=""; ocl_l=""; no_ocl=1
    if [ "${NO_OPENCL:-}" != "1" ] && [ -z "${CROSS:-}" ] && pkg-config --exists OpenCL 2>/dev/null; then
        ocl_c=$(pkg-config --cflags OpenCL); ocl_l=$(pkg-config --libs OpenCL); no_ocl=0
        # headers present but unusable (e.g. a loader without headers) -> host backend only
        printf '#define CL_TARGET_OPENCL_VERSION 120\n#include <CL/cl.h>\nint main(void){return 0;}\n' > /tmp/pcanbnn-cfg-$$.c
        if ! $cc $ocl_c /tmp/pcanbnn-cfg-$$.c $ocl_l -o /tmp/pcanbnn-cfg-$$ >/dev/null 2>&1; then
            ocl_c=""; ocl_l=""; no_ocl=1
        fi
        rm -f /tmp/pcanbnn-cfg-$$.c /tmp/pcanbnn-cfg-$$
    fi
    if [ "$no_ocl" = 1 ] && [ "${NO_OPENCL:-}" != "1" ] && [ -z "${CROSS:-}" ]; then
        echo "config: no OpenCL headers/loader found: the core is built with the host backend only" >&2
    fi
    echo "CORE_NO_OPENCL := $no_ocl"
    echo "CORE_CFLAGS := $ocl_c"
    echo "CORE_LIBS := $ocl_l"
    if [ -n "${CROSS:-}" ]; then
        # the target's cmocka, unpacked by deps.sh into EXT_DIR (the header is the native one)
        triplet=$(echo "$CROSS" | sed 's/-$//')
        echo "CORE_TEST_CFLAGS :="
        echo "CORE_TEST_LIBS := -L${EXT_DIR:?}/usr/lib/$triplet -l:libcmocka.so.0"
    else
        echo "CORE_TEST_CFLAGS := $(pkg-config --cflags cmocka 2>/dev/null || true)"
        echo "CORE_TEST_LIBS := $(pkg-config --libs cmocka 2>/dev/null || echo -lcmocka)"
    fi
    # the core's tests need cmocka; without it `make core` builds the libraries and examples only
    printf '#include <stdarg.h>\n#include <stddef.h>\n#include <setjmp.h>\n#include <stdint.h>\n#include <cmocka.h>\nint main(void){return 0;}\n' \
        > /tmp/pcanbnn-cmocka-$$.c
    if $cc -c /tmp/pcanbnn-cmocka-$$.c -o /tmp/pcanbnn-cmocka-$$.o >/dev/null 2>&1; then have=1; else have=0
        echo "config: cmocka not found: the core's tests are not built (Debian: libcmocka-dev)" >&2; fi
    rm -f /tmp/pcanbnn-cmocka-$$.c /tmp/pcanbnn-cmocka-$$.o
    echo "CORE_HAVE_CMOCKA := $have"
    exit 0
fi
cv_c=$(pkg-config --cflags opencv4)
cv_l="-lopencv_dnn -lopencv_ximgproc -lopencv_saliency -lopencv_calib3d -lopencv_features2d -lopencv_flann"
cv_l="$cv_l -lopencv_imgcodecs -lopencv_imgproc -lopencv_core"
echo "PKG_CFLAGS :="
echo "PKG_CXXFLAGS := $cv_c $(pkg-config --cflags eigen3)"
echo "PKG_LIBS := $cv_l -llz4"
echo "BENCH_LIBS := $(pkg-config --libs openblas)"
echo "BENCH_CFLAGS := $(pkg-config --cflags openblas)"
