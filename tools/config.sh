#!/bin/sh
# config.sh — write the package flags as make variables, after deps.sh has run.
# OpenCV: only the modules we use (the full opencv4 .pc pulls in every contrib module). FLANN is used header-only
# (its .pc drags in HDF5 and MPI, which we do not need); it wants lz4.
set -e
ocl_c=""; ocl_l=""
if [ "${NO_OPENCL:-}" != "1" ]; then ocl_c=$(pkg-config --cflags OpenCL); ocl_l=$(pkg-config --libs OpenCL); fi
cv_c=$(pkg-config --cflags opencv4)
cv_l="-lopencv_dnn -lopencv_ximgproc -lopencv_saliency -lopencv_calib3d -lopencv_features2d -lopencv_flann"
cv_l="$cv_l -lopencv_imgcodecs -lopencv_imgproc -lopencv_core"
echo "PKG_CFLAGS := $ocl_c"
echo "PKG_CXXFLAGS := $ocl_c $cv_c $(pkg-config --cflags eigen3)"
echo "PKG_LIBS := $cv_l $ocl_l -llz4"
echo "TEST_LIBS := $(pkg-config --libs cmocka)"
echo "BENCH_LIBS := $(pkg-config --libs openblas)"
echo "BENCH_CFLAGS := $(pkg-config --cflags openblas)"
