/* cl_hamming.h — host side of kernels/hamming.cl: the bit-sliced database on the device and the launch of ADC
 * minima for a batch of queries (internal; not compiled with NO_OPENCL=1). Arguments are checked by the caller
 * (src/capi/hamming_api.c); this layer only reports OpenCL and memory failures. */
#ifndef PCANBNN_CL_HAMMING_H
#define PCANBNN_CL_HAMMING_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

struct cl_runtime;
typedef struct cl_hamming cl_hamming_t;

/* Bit-sliced layout of a CSR database, as kernels/hamming.cl reads it (see the comment at its top): `vw` uint
 * words per vector, blocks of 32·vw images. Plain host arrays, also used by the tests to check the layout. */
typedef struct cl_hamming_layout {
    unsigned bits, vw;
    unsigned npl;                       /* planes per bit: 2 = the bit and its complement (COMPL = 1), else 1 */
    size_t n_images, n_blocks, n_slots; /* n_slots: Σ over blocks of the largest code count in the block */
    uint32_t *slot_off;                 /* [n_blocks + 1] */
    uint32_t *planes;                   /* [n_slots][bits][npl][vw] */
    uint32_t *empty;                    /* [n_blocks][vw] */
} cl_hamming_layout_t;

/* Build the layout from codes (uint32_t words for bits ≤ 32, else uint64_t) and off (n_images + 1). */
pcanbnn_status_t cl_hamming_layout_build(cl_hamming_layout_t *lay, const void *codes, const uint32_t *off,
                                         size_t n_images, unsigned bits, unsigned vw, unsigned npl,
                                         int threads);
void cl_hamming_layout_release(cl_hamming_layout_t *lay);

/* Upload the database; the object borrows rt (and lock, held around every launch), which must outlive it. */
pcanbnn_status_t cl_hamming_create(cl_hamming_t **out, struct cl_runtime *rt, pthread_mutex_t *lock,
                                   const void *codes, const uint32_t *off, size_t n_images, unsigned bits,
                                   int threads);
void cl_hamming_destroy(cl_hamming_t *h);

/* scores[nq × n_images], minima (NULL or [q_off[nq] × n_images]) as pcanbnn_hamdb_scores describes them. */
pcanbnn_status_t cl_hamming_scores(cl_hamming_t *h, uint32_t *scores, uint8_t *minima, const void *q_codes,
                                   const uint32_t *q_off, size_t nq, unsigned radius);

/* The -D options the program was built with (for diagnostics). */
const char *cl_hamming_options(const cl_hamming_t *h);

#ifdef __cplusplus
}
#endif

#endif
