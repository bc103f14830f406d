/* backend.h — the one backend rule of the public compute objects (internal; dense layers, projectors, Hamming
 * databases in src/capi/): an object made on a context whose resolved backend is OPENCL runs on that device
 * (src/cl/), else on the host twin (src/host/). The context resolves AUTO once, at pcanbnn_context_create (OpenCL
 * when a device builds the kernels, else the host with one warning line); objects never fall back on their own,
 * so a device failure is reported, not hidden. Builds with NO_OPENCL=1 compile only the host calls.
 *
 *   st = CAPI_BACKEND(capi_on_device(ctx), cl_x_create(&o->cl, ...), host_x_init(&o->host, ...));
 *   if (st) return capi_failed(st, o, "pcanbnn_x_create(%zu)", n);   (frees o, prefixes the detail)
 *   st = CAPI_BACKEND(CAPI_HAS_DEVICE(o), cl_x_run(o->cl, ...), host_x_run(&o->host, ...));  (a call on it)
 *   CAPI_DEVICE_ONLY(cl_x_destroy(o->cl));                                                   (its release)
 *
 * Each object keeps its device part in a member `cl` (absent in NO_OPENCL builds) and its host twin in `host`. */
#ifndef PCANBNN_CAPI_BACKEND_H
#define PCANBNN_CAPI_BACKEND_H

#include <stdarg.h>
#include <stdlib.h>

#include "core/context.h"
#include "core/error.h"

#ifndef PCANBNN_NO_OPENCL
/* 1 when objects made on ctx run on its OpenCL device */
static inline int capi_on_device(const pcanbnn_context_t *ctx) { return ctx->backend == PCANBNN_BACKEND_OPENCL; }
/* 1 when the object (one with a `cl` member) was made on the device */
#define CAPI_HAS_DEVICE(obj) ((obj)->cl != NULL)
/* device_call when on_device, else host_call; both are pcanbnn_status_t expressions */
#define CAPI_BACKEND(on_device, device_call, host_call) ((on_device) ? (device_call) : (host_call))
/* a statement about the device part only (its release): dropped in NO_OPENCL builds */
#define CAPI_DEVICE_ONLY(statement) statement
#else
static inline int capi_on_device(const pcanbnn_context_t *ctx) { return (void)ctx, 0; }
#define CAPI_HAS_DEVICE(obj) 0
/* (the device call's tokens are dropped unexpanded: they may name what a NO_OPENCL build lacks) */
#define CAPI_BACKEND(on_device, device_call, host_call) (host_call)
#define CAPI_DEVICE_ONLY(statement)
#endif

/* The failure of an object's create on either backend: frees the half-made object (calloc'ed, nothing else owned
 * yet) and returns st with the call's description in front of the backend's detail. */
pcanbnn_status_t capi_failed(pcanbnn_status_t st, void *obj, const char *fmt, ...) ERR_PRINTF(3, 4);

#endif
