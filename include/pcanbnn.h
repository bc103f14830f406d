/*
 * pcanbnn.h — the public C ABI of pcanbnn (pure C99).
 *
 * pcanbnn localizes a robot from one camera frame against a map of posed view images, after
 * "Self-localization from Images with Small Overlap" (PCA-NBNN): 21 scene parts per image, a DCNN feature
 * per part, PCA and short binary codes, and an asymmetric image-to-class NBNN Hamming score per place.
 *
 * Conventions (the whole header follows them):
 *  - Every call that can fail returns pcanbnn_status_t (0 = OK, negative = error). On failure the outputs and
 *    any files are left as they were, and pcanbnn_last_error() gives a per-thread detail line.
 *  - Objects are opaque: pcanbnn_X_create(&out, ...) / pcanbnn_X_destroy(x); destroy(NULL) is a no-op.
 *  - Arrays are row-major with their shapes stated; "borrowed" pointers stay owned by the caller and are only
 *    read during the call unless the declaration says otherwise; "copied" data may be freed right after.
 *  - Threading: a context and the objects made from it may be used from several threads; calls on one context
 *    are serialised internally. Read-only objects (a built map) are shareable; scratch objects (sessions) are
 *    per thread. The library never changes OpenMP's global state.
 *
 * Sections below are owned by modules; each is delimited by "section:" / "end:" comments.
 */
#ifndef PCANBNN_H
#define PCANBNN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ==== section: core ==== */

#if defined(PCANBNN_BUILDING) && defined(__GNUC__)
#define PCANBNN_API __attribute__((visibility("default")))
#else
#define PCANBNN_API
#endif

#if defined(__GNUC__)
#define PCANBNN_NODISCARD __attribute__((warn_unused_result))
#else
#define PCANBNN_NODISCARD
#endif

/** Version of this header. The library's run-time version is pcanbnn_version_number(). */
#define PCANBNN_VERSION_MAJOR 0
#define PCANBNN_VERSION_MINOR 1
#define PCANBNN_VERSION_PATCH 0
#define PCANBNN_VERSION_NUMBER \
    (PCANBNN_VERSION_MAJOR * 10000 + PCANBNN_VERSION_MINOR * 100 + PCANBNN_VERSION_PATCH)
#define PCANBNN_VERSION_STRING "0.1.0"

/** Run-time library version, same encoding as PCANBNN_VERSION_NUMBER. */
PCANBNN_API unsigned pcanbnn_version_number(void);
/** Run-time library version as "MAJOR.MINOR.PATCH"; static storage. */
PCANBNN_API const char *pcanbnn_version_string(void);

/** Status codes. Values are pinned: new codes are only ever appended. */
typedef enum pcanbnn_status {
    PCANBNN_OK = 0,
    PCANBNN_ERR_INVALID_ARGUMENT = -1, /* NULL pointer, zero or mismatched size, value out of range */
    PCANBNN_ERR_OUT_OF_MEMORY = -2,
    PCANBNN_ERR_IO = -3,             /* a file could not be opened, read, written or renamed */
    PCANBNN_ERR_FORMAT = -4,         /* malformed input: a file, a line or a field is not what was expected */
    PCANBNN_ERR_CHECKSUM = -5,       /* a file's checksum does not match its contents */
    PCANBNN_ERR_VERSION = -6,        /* a file or object has an unsupported format version */
    PCANBNN_ERR_NOT_FOUND = -7,      /* a named thing (file, device, layer, image) does not exist */
    PCANBNN_ERR_UNSUPPORTED = -8,    /* valid request this build or device cannot serve */
    PCANBNN_ERR_OPENCL = -9,         /* an OpenCL call failed; the detail names the call */
    PCANBNN_ERR_NO_DEVICE = -10,     /* no OpenCL device builds our programs */
    PCANBNN_ERR_BUILD = -11,         /* an OpenCL program failed to build; the detail has the log */
    PCANBNN_ERR_CANCELLED = -12,     /* a progress callback asked to stop */
    PCANBNN_ERR_INTERNAL = -13,      /* a bug: please report the detail */
    PCANBNN_ERR_BACKEND = -14        /* an external library (OpenCV, Eigen, FLANN) failed */
} pcanbnn_status_t;

/** Static English text for a status ("invalid argument"); never NULL, also for unknown codes. */
PCANBNN_API const char *pcanbnn_status_string(pcanbnn_status_t status);
/** Detail of the last failure on the calling thread ("map.pcanbnn: checksum mismatch in section 3"), or "" if
 *  none. Thread-local storage owned by the library, valid until the next pcanbnn call on this thread. */
PCANBNN_API const char *pcanbnn_last_error(void);
/** Forget the calling thread's last error detail. */
PCANBNN_API void pcanbnn_clear_error(void);

/** Log levels for the log sink. */
typedef enum pcanbnn_log_level {
    PCANBNN_LOG_ERROR = 0,
    PCANBNN_LOG_WARN = 1,
    PCANBNN_LOG_INFO = 2,
    PCANBNN_LOG_DEBUG = 3
} pcanbnn_log_level_t;

/** Log sink: receives one line (no trailing newline). The library never prints by itself; without a sink,
 *  warnings and errors go to stderr. `user` is passed through untouched. */
typedef void (*pcanbnn_log_fn)(void *user, pcanbnn_log_level_t level, const char *line);
/** Install a process-wide log sink (NULL restores the stderr default) and the most verbose level passed on. */
PCANBNN_API void pcanbnn_set_log(pcanbnn_log_fn fn, void *user, pcanbnn_log_level_t max_level);

/** Progress callback for long work: `stage` names the stage ("features", "render"), done/total count units.
 *  Return 0 to continue, non-zero to cancel (the call then fails with PCANBNN_ERR_CANCELLED). */
typedef int (*pcanbnn_progress_fn)(void *user, const char *stage, uint64_t done, uint64_t total);

/* ---- context and backends ---- */

typedef enum pcanbnn_backend {
    PCANBNN_BACKEND_AUTO = 0,   /* OpenCL when a device builds our programs, else host (one warning line) */
    PCANBNN_BACKEND_OPENCL = 1, /* OpenCL only: fails with PCANBNN_ERR_NO_DEVICE when none works */
    PCANBNN_BACKEND_HOST = 2    /* C + OpenMP host implementations */
} pcanbnn_backend_t;

/** Static name of a backend: "auto", "opencl", "host". */
PCANBNN_API const char *pcanbnn_backend_name(pcanbnn_backend_t backend);

typedef struct pcanbnn_context pcanbnn_context_t;

/** Create a context.
 *  `device` chooses the OpenCL device: NULL uses the environment variable PCANBNN_DEVICE, and if that is unset
 *  the first GPU, else the first device. A spec is "P:D" (platform and device index, as pcanbnn_device_list
 *  numbers them), or a case-insensitive substring of "platform name / device name". The string is copied.
 *  In AUTO the context falls back to the host backend (with one warning line) when no device works.
 *  The caller owns *out and frees it with pcanbnn_context_destroy. */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_context_create(pcanbnn_context_t **out,
                                                                     pcanbnn_backend_t backend,
                                                                     const char *device);
/** Destroy a context; NULL is a no-op. Objects made from it must be destroyed first. */
PCANBNN_API void pcanbnn_context_destroy(pcanbnn_context_t *ctx);
/** The backend the context actually uses (OPENCL or HOST, never AUTO). */
PCANBNN_API pcanbnn_backend_t pcanbnn_context_backend(const pcanbnn_context_t *ctx);

/** Context options, set by key. Keys are pinned; pcanbnn_context_option_bounds gives the valid range. */
typedef enum pcanbnn_option {
    PCANBNN_OPT_THREADS = 1 /* host threads for this context's work; 0 = all cores (default) */
} pcanbnn_option_t;
PCANBNN_API pcanbnn_status_t pcanbnn_context_set_option(pcanbnn_context_t *ctx, pcanbnn_option_t key,
                                                        int64_t value);
PCANBNN_API pcanbnn_status_t pcanbnn_context_get_option(const pcanbnn_context_t *ctx, pcanbnn_option_t key,
                                                        int64_t *value);
PCANBNN_API pcanbnn_status_t pcanbnn_context_option_bounds(pcanbnn_option_t key, int64_t *min_value,
                                                           int64_t *max_value);

/** One OpenCL device as seen by pcanbnn. Plain data, filled by the library. */
typedef struct pcanbnn_device_info {
    int platform_index;
    int device_index;
    int is_gpu;                 /* 1 for CL_DEVICE_TYPE_GPU, 0 otherwise */
    int compute_units;
    uint64_t global_mem_bytes;
    char platform_name[128];
    char device_name[128];
    char device_version[128];   /* CL_DEVICE_VERSION */
    char c_version[64];         /* CL_DEVICE_OPENCL_C_VERSION */
    char driver_version[64];
} pcanbnn_device_info_t;

/** List OpenCL devices into out[0 .. capacity-1] (out may be NULL when capacity is 0); *count receives the
 *  total number found (possibly > capacity). No platform at all is not an error: *count = 0. */
PCANBNN_API pcanbnn_status_t pcanbnn_device_list(pcanbnn_device_info_t *out, size_t capacity, size_t *count);
/** Describe the device a context uses (PCANBNN_ERR_UNSUPPORTED for a host context). */
PCANBNN_API pcanbnn_status_t pcanbnn_context_device(const pcanbnn_context_t *ctx, pcanbnn_device_info_t *info);
/** Folder of the compiled-kernel cache: $XDG_CACHE_HOME/pcanbnn or ~/.cache/pcanbnn. Static storage. */
PCANBNN_API const char *pcanbnn_kernel_cache_dir(void);
/** Build options (the -D knobs) of the named program ("dense", "project", "hamming") as built by this context;
 *  copied into buf (NUL-terminated, truncated to size). PCANBNN_ERR_NOT_FOUND if not built yet. */
PCANBNN_API pcanbnn_status_t pcanbnn_context_program_options(pcanbnn_context_t *ctx, const char *program,
                                                             char *buf, size_t size);
/** Build all of the context's OpenCL programs now (normally built on first use). No-op for host. */
PCANBNN_API pcanbnn_status_t pcanbnn_context_warmup(pcanbnn_context_t *ctx);

/* ==== end: core ==== */

/* ==== section: kernels ==== */

/** Activation applied by the dense layer. */
typedef enum pcanbnn_activation {
    PCANBNN_ACT_NONE = 0,
    PCANBNN_ACT_RELU = 1,
    PCANBNN_ACT_RELU6 = 2
} pcanbnn_activation_t;

typedef struct pcanbnn_dense pcanbnn_dense_t;

/** A dense (fully connected) layer with weights uploaded once: Y = act(X · Wᵀ + b).
 *  W: N × K row-major (the layout of Caffe InnerProduct / ONNX Gemm with transB, and of a 1×1 conv's
 *  out_channels × in_channels), copied; bias: N floats or NULL (zero), copied. K, N ≥ 1.
 *  The object keeps a reference to ctx, which must outlive it. */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_dense_create(pcanbnn_dense_t **out,
                                                                   pcanbnn_context_t *ctx, const float *W,
                                                                   const float *bias, size_t N, size_t K,
                                                                   pcanbnn_activation_t act);
PCANBNN_API void pcanbnn_dense_destroy(pcanbnn_dense_t *dense);
/** Forward B rows: X is B × K (borrowed). With pool = 1, Y is B × N. With pool = P > 1, B must be a multiple of P
 *  and Y is (B/P) × N, the mean of each group of P consecutive activated rows (1×1-conv head + global average
 *  pool). Y is caller-owned. */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_dense_forward(pcanbnn_dense_t *dense, float *Y,
                                                                    const float *X, size_t B, size_t pool);

/** Flags of a projector. */
#define PCANBNN_PROJECT_L2_BEFORE 1u /* L2-normalise each input row before subtracting the mean */
#define PCANBNN_PROJECT_L2_AFTER 2u  /* L2-normalise each projected row */

typedef struct pcanbnn_projector pcanbnn_projector_t;

/** A linear projection Z = (X − μ) · P, optionally followed by binary codes.
 *  mean: D floats (NULL = zero), P: D × d row-major, copied; d ≥ 1 (128/256/512 are the tuned sizes).
 *  R: d' × bits row-major (copied) with 1 ≤ d' ≤ d and 1 ≤ bits ≤ 64, or NULL with bits = 0 when no codes
 *  are wanted. Codes are the sign bits (x ≥ 0 → 1) of Z[:, :d'] · R. The object keeps a reference to ctx. */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_projector_create(pcanbnn_projector_t **out,
                                                                       pcanbnn_context_t *ctx,
                                                                       const float *mean, const float *P,
                                                                       size_t D, size_t d, const float *R,
                                                                       size_t d_prime, unsigned bits,
                                                                       unsigned flags);
PCANBNN_API void pcanbnn_projector_destroy(pcanbnn_projector_t *proj);
/** Z (n × d, caller-owned) = projection of X (n × D, borrowed). */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_projector_project(pcanbnn_projector_t *proj, float *Z,
                                                                        const float *X, size_t n);
/** codes (n words, caller-owned): uint32_t words when bits ≤ 32, else uint64_t; bit i (LSB first) is the sign
 *  of column i of Z[:, :d'] · R. X is n × D (borrowed). */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_projector_encode(pcanbnn_projector_t *proj, void *codes,
                                                                       const float *X, size_t n);

typedef struct pcanbnn_hamdb pcanbnn_hamdb_t;

/** A database of binary codes in CSR layout for ADC minima: image j owns codes[off[j] .. off[j+1]).
 *  codes: off[n_images] words, uint32_t when bits ≤ 32 else uint64_t; off: n_images + 1 entries, off[0] = 0,
 *  non-decreasing. Both copied. 1 ≤ bits ≤ 64; bits above `bits` must be zero. Keeps a reference to ctx. */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_hamdb_create(pcanbnn_hamdb_t **out,
                                                                   pcanbnn_context_t *ctx, const void *codes,
                                                                   const uint32_t *off, size_t n_images,
                                                                   unsigned bits);
PCANBNN_API void pcanbnn_hamdb_destroy(pcanbnn_hamdb_t *db);
/** Number of images and codes in the database. */
PCANBNN_API size_t pcanbnn_hamdb_images(const pcanbnn_hamdb_t *db);
PCANBNN_API size_t pcanbnn_hamdb_codes(const pcanbnn_hamdb_t *db);

/** Sentinel score of an image without codes, and sentinel minimum of a query code against it. */
#define PCANBNN_SCORE_EMPTY UINT32_MAX
#define PCANBNN_MIN_EMPTY 255u

/** ADC minima for nq queries in one launch. Query i owns q_codes[q_off[i] .. q_off[i+1]) (at most 32 codes,
 *  same word type as the database), q_off has nq + 1 entries. For every (query i, image j):
 *     scores[i * n_images + j] = Σ_a min_g max(0, popcount(q_a XOR g) − radius)
 *  (eq. (2) with full-library place classes of radius r; PCANBNN_SCORE_EMPTY when image j has no codes; 0 for a
 *  query with no codes). If minima is not NULL, minima[(q_off[i] + a) * n_images + j] receives the per-query-code
 *  minimum (PCANBNN_MIN_EMPTY for an empty image). Outputs are caller-owned; inputs borrowed. */
PCANBNN_API PCANBNN_NODISCARD pcanbnn_status_t pcanbnn_hamdb_scores(pcanbnn_hamdb_t *db, uint32_t *scores,
                                                                   uint8_t *minima, const void *q_codes,
                                                                   const uint32_t *q_off, size_t nq,
                                                                   unsigned radius);

/* ==== end: kernels ==== */

/* ==== section: dataset ==== */
/* ==== end: dataset ==== */

/* ==== section: vfc ==== */
/* ==== end: vfc ==== */

/* ==== section: parts ==== */
/* ==== end: parts ==== */

/* ==== section: cnn ==== */
/* ==== end: cnn ==== */

/* ==== section: features ==== */
/* ==== end: features ==== */

/* ==== section: map ==== */
/* ==== end: map ==== */

/* ==== section: eval ==== */
/* ==== end: eval ==== */

#ifdef __cplusplus
}
#endif

#endif /* PCANBNN_H */
