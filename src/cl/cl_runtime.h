/* cl_runtime.h — OpenCL runtime: device choice, embedded program sources, build with -D knobs, on-disk binary
 * cache, and the one check macro for every cl* call (internal; not compiled with NO_OPENCL=1). */
#ifndef PCANBNN_CL_RUNTIME_H
#define PCANBNN_CL_RUNTIME_H

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <stdint.h>

#include "core/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cl_runtime cl_runtime_t;

/* Open the device chosen by `spec` (see pcanbnn_context_create), create its context and an in-order queue. */
pcanbnn_status_t clrt_create(cl_runtime_t **out, const char *spec);
void clrt_destroy(cl_runtime_t *rt);

cl_context clrt_context(const cl_runtime_t *rt);
cl_command_queue clrt_queue(const cl_runtime_t *rt);
cl_device_id clrt_device(const cl_runtime_t *rt);
/* Fill `info` for the runtime's device. */
void clrt_device_info(const cl_runtime_t *rt, pcanbnn_device_info_t *info);

/* The program `name` ("dense", "project", "hamming": kernels/<name>.cl embedded at build time) built with
 * `options` (e.g. "-DTILE_M=8 -DTILE_N=32"). Programs are kept per (name, options) for the runtime's life and
 * cached on disk; the returned program is owned by the runtime. */
pcanbnn_status_t clrt_program(cl_runtime_t *rt, const char *name, const char *options, cl_program *out);
/* Options of the last program built under `name`, or NULL. */
const char *clrt_program_options(const cl_runtime_t *rt, const char *name);

/* Build every embedded program with its default knobs (proves the device builds our programs). */
pcanbnn_status_t clrt_warmup(cl_runtime_t *rt);
/* Name of the i-th embedded program, or NULL past the end. */
const char *clrt_program_name(int i);
/* Path of the cache file that holds program `name` built with `options` on this device. */
pcanbnn_status_t clrt_cache_file(const cl_runtime_t *rt, const char *name, const char *options, char *buf,
                                 size_t size);

/* FNV-1a-64 of (program source, options, platform version, device name, driver version): the cache's key. */
uint64_t clrt_program_key(const cl_runtime_t *rt, const char *name, const char *options);
/* 1 when the kernel cache folder may be used (created when `create`), else 0 (said once at INFO level). */
int clrt_cache_dir_ready(int create);

/* Make *buf hold at least `bytes` (contents not kept): keeps a large enough buffer, else releases it and creates
 * one of exactly `bytes` with `flags`; *cap tracks the size. For per-call scratch that grows on demand. */
pcanbnn_status_t clrt_buffer_reserve(cl_context c, cl_mem *buf, size_t *cap, size_t bytes, cl_mem_flags flags);

/* Embedded source of kernels/<name>.cl, or NULL. */
const char *clrt_source(const char *name, size_t *len);

/* Human name of an OpenCL error code ("CL_OUT_OF_RESOURCES"). */
const char *clrt_error_name(cl_int err);

/* Check an OpenCL call; on failure set the detail (call text, code name, file:line) and return
 * PCANBNN_ERR_OPENCL from the enclosing function. For cleanup paths use CL_CHECK_GOTO. */
#define CL_CHECK(call)                                                                                \
    do {                                                                                              \
        cl_int cl_check_err_ = (call);                                                                \
        if (cl_check_err_ != CL_SUCCESS)                                                              \
            return err_set(PCANBNN_ERR_OPENCL, "%s failed: %s (%d) at %s:%d", #call,                   \
                           clrt_error_name(cl_check_err_), (int)cl_check_err_, __FILE__, __LINE__);    \
    } while (0)

#define CL_CHECK_GOTO(call, status_var, label)                                                        \
    do {                                                                                              \
        cl_int cl_check_err_ = (call);                                                                \
        if (cl_check_err_ != CL_SUCCESS) {                                                            \
            status_var = err_set(PCANBNN_ERR_OPENCL, "%s failed: %s (%d) at %s:%d", #call,             \
                                 clrt_error_name(cl_check_err_), (int)cl_check_err_, __FILE__, __LINE__); \
            goto label;                                                                               \
        }                                                                                             \
    } while (0)

#ifdef __cplusplus
}
#endif

#endif
