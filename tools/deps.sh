#!/bin/sh
# deps.sh — install the Debian packages pcanbnn needs, only those missing. Run by `make deps` and by every
# target that builds (through build/.deps-ok or build/.deps-core-ok). Needs root or sudo when something is missing.
#   deps.sh full   the full library, its tests, benchmarks and the demo (OpenCV, Eigen, FLANN, OpenBLAS, ...)
#   deps.sh core   the core: nothing beyond a C toolchain natively (OpenCL and cmocka are used when present);
#                  with CROSS=aarch64-linux-gnu- the cross compiler, its OpenMP runtime, qemu-user and the arm64
#                  cmocka (Debian multiarch) for the emulated tests.
set -e
mode=${1:-full}
arch_add=""
if [ "$mode" = core ]; then
    PKGS=""
    if [ -n "${CROSS:-}" ]; then
        triplet=$(echo "$CROSS" | sed 's/-$//')
        case "$triplet" in
        aarch64-linux-gnu) darch=arm64 ;;
        *) echo "deps: no package list for CROSS=$CROSS (known: aarch64-linux-gnu-)" >&2; exit 1 ;;
        esac
        PKGS="gcc-$triplet libgomp1-$darch-cross libc6-dev-$darch-cross qemu-user libcmocka-dev:$darch"
        arch_add=$darch
    fi
else
    PKGS="pkg-config xxd libopencv-dev libopencv-contrib-dev libeigen3-dev libflann-dev liblz4-dev libopenblas-dev
libcmocka-dev python3 python3-venv python3-pip"
    if [ "${NO_OPENCL:-}" != "1" ]; then
        PKGS="$PKGS ocl-icd-opencl-dev opencl-headers ocl-icd-libopencl1 pocl-opencl-icd clinfo"
    fi
fi
missing=""
for p in $PKGS; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
if [ -z "$missing" ]; then
    exit 0
fi
echo "deps: installing:$missing"
SUDO=""
if [ "$(id -u)" != "0" ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
        echo "deps: need root (or sudo) to install:$missing" >&2; exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
if [ -n "$arch_add" ] && ! dpkg --print-foreign-architectures | grep -qx "$arch_add"; then
    $SUDO dpkg --add-architecture "$arch_add"
fi
$SUDO apt-get update -q >/dev/null || $SUDO apt-get update
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $missing
