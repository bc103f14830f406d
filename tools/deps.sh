#!/bin/sh
# deps.sh — install the Debian packages pcanbnn needs, only those missing. Run by `make deps` and by every
# target that builds (through build/.deps-ok). Needs root or sudo when something is missing.
set -e
PKGS="pkg-config xxd libopencv-dev libopencv-contrib-dev libeigen3-dev libflann-dev liblz4-dev libopenblas-dev
libcmocka-dev python3 python3-venv python3-pip"
if [ "${NO_OPENCL:-}" != "1" ]; then
    PKGS="$PKGS ocl-icd-opencl-dev opencl-headers ocl-icd-libopencl1 pocl-opencl-icd clinfo"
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
$SUDO apt-get update -q >/dev/null || $SUDO apt-get update
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $missing
