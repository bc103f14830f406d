/* ham_impl.h — what hamming.c shares with its per-level files (hamming_avx512.c, hamming_avx2.c,
 * hamming_neon.c and the generic bit-sliced template ham_sliced.h), internal to src/host/. */
#ifndef PCANBNN_HOST_HAM_IMPL_H
#define PCANBNN_HOST_HAM_IMPL_H

#include <stddef.h>
#include <stdint.h>

#include "host/hamming.h"

#define HAM_QG 8  /* queries per OpenMP task: a block is reused from L1 by all of them */
#define HAM_BC 16 /* slot-major blocks per OpenMP task (512 images) */

/* One (query, block) pair of the slot-major layout. The output pointers are already offset to the block's first
 * image: sc = scores row, mn = minima row of the query's first code (NULL when not wanted), both with row stride
 * n_images; nl = valid lanes (images) in this block. */
typedef struct blk_args {
    const void *g;      /* the block's first slot */
    uint32_t ns;        /* slots */
    uint32_t empty;     /* lane mask of empty images */
    const uint64_t *q;  /* query codes */
    uint32_t na;
    unsigned r;         /* radius, clamped to 255 */
    uint32_t *sc;
    uint8_t *mn;
    size_t stride;
    unsigned nl;
} blk_args_t;

typedef void (*ham_blk_fn)(const blk_args_t *A);

/* Bit-sliced scores of queries [0, nq) (q64: their codes as 64-bit words, q64[q_off[i] − a_first] the first of
 * query i) over h->sl, OpenMP over (query group, block) tasks. One per level, each with its own lane count. */
typedef void (*ham_sliced_fn)(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
                              size_t a_first, const uint32_t *q_off, size_t nq, unsigned r, int threads);

/* byte i of ham_spread8[x] is bit i of x: turns 8 lanes of a bit plane into 8 byte-sized 0/1 counts */
extern const uint64_t ham_spread8[256];

#if defined(__x86_64__)
/* hamming_avx512.c: vpopcnt loops for the slot-major layout (width 2, 4 or 8 bytes) and the 512-lane sliced path
 * (1 .. 26 bits, see HAM_SLICED in hamming.c) */
ham_blk_fn ham_avx512_blk(unsigned width);
void ham_avx512_sliced(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
                       size_t a_first, const uint32_t *q_off, size_t nq, unsigned r, int threads);
/* hamming_avx2.c: the generic sliced path on 256 lanes (vw = 8), any bits */
void ham_avx2_sliced(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
                     size_t a_first, const uint32_t *q_off, size_t nq, unsigned r, int threads);
/* hamming.c: the generic sliced path on 128 lanes of SSE2 (vw = 4), any bits */
void ham_sse2_sliced(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
                     size_t a_first, const uint32_t *q_off, size_t nq, unsigned r, int threads);
#endif
#if defined(__aarch64__)
/* hamming_neon.c: the generic sliced path on 128 lanes of NEON (vw = 4), any bits */
void ham_neon_sliced(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
                     size_t a_first, const uint32_t *q_off, size_t nq, unsigned r, int threads);
#endif

#endif
