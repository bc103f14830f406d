/* cl_hamming.c — host side of kernels/hamming.cl (layout and scheme are described there). */
#include "cl/cl_hamming.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cl/cl_runtime.h"
#include "host/hamming.h"

/* Knobs (PoCL 3.1 / skylake-avx512, one thread, 20-bit codes, 21 × 21 per image, 10^5 images, pairs/s):
 * VW = 16 (zmm, 512 images per block) 3.7e10 against VW = 8 (ymm) 2.4e10; COMPL: see below. QPW = 8 queries per work-item amortises the per-work-item start while a batch of
 * 64 still gives 8 columns of work-items. */
#ifndef CLH_VW
#define CLH_VW 16
#endif
#ifndef CLH_QPW
#define CLH_QPW 8
#endif
/* COMPL = 1 (complement planes) only while the sliced database stays under 16 MB (ham_slices_npl): beyond the caches a
 * call streams the whole database, and the doubled planes cost more than the XOR they save (10^6 images, one
 * query: 2.3e10 pairs/s with COMPL = 0 against 1.9e10; 10^5 images, 8 queries: 3.4e10 against 3.7e10). Define
 * CLH_COMPL to force either. */
#ifndef CLH_EXTRA_OPTIONS
#define CLH_EXTRA_OPTIONS "" /* e.g. " -DHAM_PORTABLE" to test the plain-OpenCL logic on an AVX-512 device */
#endif
#define CLH_LANES (32 * CLH_VW)
#ifndef CLH_CHUNK_BYTES
#define CLH_CHUNK_BYTES ((size_t)256 << 20) /* most output bytes (scores + minima) of one launch */
#endif

struct cl_hamming {
    cl_runtime_t *rt;
    pthread_mutex_t *lock;
    unsigned bits;
    size_t n_images, n_blocks;
    char options[128];
    cl_kernel kernel;
    cl_mem planes, slot_off, empty;
    cl_mem q_codes, q_off, scores, minima; /* per-call buffers, grown on demand */
    size_t q_codes_n, q_off_n, scores_bytes, minima_bytes;
};

static uint64_t code_at(const void *codes, unsigned bits, size_t i)
{
    return bits <= 32 ? ((const uint32_t *)codes)[i] : ((const uint64_t *)codes)[i];
}

void cl_hamming_destroy(cl_hamming_t *h)
{
    if (!h) return;
    if (h->kernel) clReleaseKernel(h->kernel);
    cl_mem *m[] = {&h->planes, &h->slot_off, &h->empty, &h->q_codes, &h->q_off, &h->scores, &h->minima};
    for (size_t i = 0; i < sizeof m / sizeof m[0]; i++)
        if (*m[i]) clReleaseMemObject(*m[i]);
    free(h);
}

const char *cl_hamming_options(const cl_hamming_t *h) { return h->options; }

static pcanbnn_status_t upload(cl_context c, cl_mem *out, const void *data, size_t bytes)
{
    cl_int err;
    *out = clCreateBuffer(c, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, (void *)data, &err);
    CL_CHECK(err);
    return PCANBNN_OK;
}

pcanbnn_status_t cl_hamming_create(cl_hamming_t **out, cl_runtime_t *rt, pthread_mutex_t *lock, const void *codes,
                                   const uint32_t *off, size_t n_images, unsigned bits, int threads)
{
    return cl_hamming_create_sliced(out, rt, lock, NULL, codes, off, n_images, bits, threads);
}

pcanbnn_status_t cl_hamming_create_sliced(cl_hamming_t **out, cl_runtime_t *rt, pthread_mutex_t *lock,
                                          const ham_slices_t *stored, const void *codes, const uint32_t *off,
                                          size_t n_images, unsigned bits, int threads)
{
    cl_hamming_t *h = calloc(1, sizeof *h);
    if (!h) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "pcanbnn_hamdb_create: out of memory");
    h->rt = rt;
    h->lock = lock;
    h->bits = bits;
    h->n_images = n_images;
#ifdef CLH_COMPL
    const int use_compl = CLH_COMPL;
#else
    /* the sliced size with complements: one bit per code and plane, two planes per bit (padding ignored) */
    const int use_compl = ham_slices_npl(off[n_images], bits) == 2; /* the host's rule, so a stored layout fits */
#endif
    snprintf(h->options, sizeof h->options, "-DBITS=%u -DVW=%d -DQPW=%d -DCOMPL=%d%s", bits, CLH_VW, CLH_QPW, use_compl,
             CLH_EXTRA_OPTIONS);
    ham_slices_t lay;
    pcanbnn_status_t st = PCANBNN_OK;
    if (stored && stored->planes && stored->vw == CLH_VW && stored->npl == (unsigned)(1 + use_compl) &&
        stored->bits == bits && stored->n_images == n_images) {
        lay = *stored; /* uploaded as it is (e.g. from a map file's mapping) */
        lay.borrowed = 1;
    } else {
        st = ham_slices_build(&lay, codes, off, n_images, bits, CLH_VW, 1 + use_compl, threads);
    }
    if (st) {
        free(h);
        return st;
    }
    h->n_blocks = lay.n_blocks;
    cl_program prog;
    cl_int err = CL_SUCCESS;
    st = clrt_program(rt, "hamming", h->options, &prog);
    if (!st) {
        h->kernel = clCreateKernel(prog, "hamming_scores", &err);
        if (err != CL_SUCCESS)
            st = err_set(PCANBNN_ERR_OPENCL, "clCreateKernel(hamming_scores) failed: %s (%d)", clrt_error_name(err),
                         (int)err);
    }
    cl_context c = clrt_context(rt);
    size_t plane_bytes = (lay.n_slots ? lay.n_slots : 1) * bits * lay.npl * CLH_VW * sizeof(uint32_t);
    if (!st) st = upload(c, &h->planes, lay.planes, plane_bytes);
    if (!st) st = upload(c, &h->slot_off, lay.slot_off, (lay.n_blocks + 1) * sizeof(uint32_t));
    if (!st) st = upload(c, &h->empty, lay.empty, lay.n_blocks * CLH_VW * sizeof(uint32_t));
    ham_slices_release(&lay);
    if (st) {
        cl_hamming_destroy(h);
        return st;
    }
    *out = h;
    return PCANBNN_OK;
}

static pcanbnn_status_t run_locked(cl_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
                                   const uint32_t *q_off, size_t nq, unsigned radius)
{
    cl_context c = clrt_context(h->rt);
    cl_command_queue q = clrt_queue(h->rt);
    size_t n_q_codes = q_off[nq];
    size_t score_bytes = nq * h->n_images * sizeof(uint32_t);
    size_t minima_bytes = minima ? n_q_codes * h->n_images : 1;
    pcanbnn_status_t st;
    if ((st = clrt_buffer_reserve(c, &h->q_codes, &h->q_codes_n, (n_q_codes ? n_q_codes : 1) * sizeof(uint64_t),
                     CL_MEM_READ_ONLY)))
        return st;
    if ((st = clrt_buffer_reserve(c, &h->q_off, &h->q_off_n, (nq + 1) * sizeof(uint32_t), CL_MEM_READ_ONLY))) return st;
    if ((st = clrt_buffer_reserve(c, &h->scores, &h->scores_bytes, score_bytes, CL_MEM_WRITE_ONLY))) return st;
    if ((st = clrt_buffer_reserve(c, &h->minima, &h->minima_bytes, minima_bytes, CL_MEM_WRITE_ONLY))) return st;
    if (n_q_codes)
        CL_CHECK(clEnqueueWriteBuffer(q, h->q_codes, CL_FALSE, 0, n_q_codes * sizeof(uint64_t), q64, 0, NULL,
                                      NULL));
    CL_CHECK(clEnqueueWriteBuffer(q, h->q_off, CL_FALSE, 0, (nq + 1) * sizeof(uint32_t), q_off, 0, NULL, NULL));
    cl_uint n_images = (cl_uint)h->n_images, nq32 = (cl_uint)nq, r = radius, want = minima != NULL;
    cl_kernel k = h->kernel;
    CL_CHECK(clSetKernelArg(k, 0, sizeof(cl_mem), &h->planes));
    CL_CHECK(clSetKernelArg(k, 1, sizeof(cl_mem), &h->slot_off));
    CL_CHECK(clSetKernelArg(k, 2, sizeof(cl_mem), &h->empty));
    CL_CHECK(clSetKernelArg(k, 3, sizeof(cl_uint), &n_images));
    CL_CHECK(clSetKernelArg(k, 4, sizeof(cl_mem), &h->q_codes));
    CL_CHECK(clSetKernelArg(k, 5, sizeof(cl_mem), &h->q_off));
    CL_CHECK(clSetKernelArg(k, 6, sizeof(cl_uint), &nq32));
    CL_CHECK(clSetKernelArg(k, 7, sizeof(cl_uint), &r));
    CL_CHECK(clSetKernelArg(k, 8, sizeof(cl_mem), &h->scores));
    CL_CHECK(clSetKernelArg(k, 9, sizeof(cl_mem), &h->minima));
    CL_CHECK(clSetKernelArg(k, 10, sizeof(cl_uint), &want));
    size_t global[2] = {h->n_blocks, (nq + CLH_QPW - 1) / CLH_QPW};
    size_t local[2] = {1, 1};
    CL_CHECK(clEnqueueNDRangeKernel(q, k, 2, NULL, global, local, 0, NULL, NULL));
    CL_CHECK(clEnqueueReadBuffer(q, h->scores, CL_FALSE, 0, score_bytes, scores, 0, NULL, NULL));
    if (minima) {
        CL_CHECK(clEnqueueReadBuffer(q, h->minima, CL_FALSE, 0, minima_bytes, minima, 0, NULL, NULL));
    }
    CL_CHECK(clFinish(q));
    return PCANBNN_OK;
}

pcanbnn_status_t cl_hamming_scores(cl_hamming_t *h, uint32_t *scores, uint8_t *minima, const void *q_codes,
                                   const uint32_t *q_off, size_t nq, unsigned radius)
{
    /* the kernel reads 64-bit query codes and offsets from 0 */
    size_t a0 = q_off[0], n_q_codes = q_off[nq] - a0;
    uint64_t *q64 = malloc((n_q_codes ? n_q_codes : 1) * sizeof *q64);
    uint32_t *qo = malloc((nq + 1) * sizeof *qo);
    if (!q64 || !qo) {
        free(q64);
        free(qo);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "pcanbnn_hamdb_scores: out of memory");
    }
    for (size_t a = 0; a < n_q_codes; a++) q64[a] = code_at(q_codes, h->bits, a0 + a);
    /* Launch in chunks of queries whose outputs fit CLH_CHUNK_BYTES of device memory (10^6 images × 64 queries
     * with minima would need 1.6 GB). A failure in a later chunk leaves the earlier chunks' outputs written. */
    const size_t n = h->n_images;
    pcanbnn_status_t st = PCANBNN_OK;
    pthread_mutex_lock(h->lock);
    for (size_t i = 0; i < nq && !st;) {
        size_t j = i, bytes = 0;
        do {
            bytes += n * sizeof(uint32_t) + (minima ? (size_t)(q_off[j + 1] - q_off[j]) * n : 0);
            j++;
        } while (j < nq && bytes + n * sizeof(uint32_t) + (minima ? (size_t)(q_off[j + 1] - q_off[j]) * n : 0) <=
                               CLH_CHUNK_BYTES);
        for (size_t k = 0; k <= j - i; k++) qo[k] = q_off[i + k] - q_off[i];
        st = run_locked(h, scores + i * n, minima ? minima + (size_t)q_off[i] * n : NULL, q64 + (q_off[i] - a0), qo,
                        j - i, radius);
        i = j;
    }
    pthread_mutex_unlock(h->lock);
    free(q64);
    free(qo);
    return st;
}
