/* hamming.c — host twin of kernels/hamming.cl (the layout is described in hamming.h). */
#include "host/hamming.h"

#include <stdlib.h>
#include <string.h>

#include "core/error.h"

#if defined(__AVX512F__) && defined(__AVX512VPOPCNTDQ__) && defined(__AVX512BW__) && defined(__AVX512VL__)
#include <immintrin.h>
#define HAM_AVX512 1
#if defined(__AVX512BITALG__)
#define HAM_BITALG 1
#endif
#endif

/* Code lengths served by the bit-sliced path on AVX-512. Its cost grows with the bits (~2.5 vpternlogd per bit and
 * 512 pairs) while vpopcntw (≤ 16 bits, 32 pairs per 3 instructions) and vpopcntd (≤ 32, 16 pairs per 3) do not:
 * one thread, 21 × 21 codes, 10^5 images, pairs/s: 12 bits 6.1e10 sliced / 4.9e10 vpopcntw, 16 bits 4.6e10 /
 * 4.8e10, 20 bits 3.9e10 / 2.6e10 (vpopcntd), 32 bits 1.8e10 / 2.6e10. So: sliced for 1 .. 14 and 17 .. 26. */
#define HAM_SLICED(bits) ((bits) <= 14 || ((bits) >= 17 && (bits) <= 26))

#define HAM_PAIRS_PER_THREAD 4e6
#define HAM_COMPL_MAX_BYTES ((size_t)16 << 20)

#define L HOST_HAM_LANES
#define QG 8  /* queries per OpenMP task: a block is reused from L1 by all of them */
#define BC 16 /* blocks per OpenMP task (512 images) */

static uint64_t code_at(const void *codes, unsigned bits, size_t i)
{
    return bits <= 32 ? ((const uint32_t *)codes)[i] : ((const uint64_t *)codes)[i];
}

void ham_slices_release(ham_slices_t *s)
{
    if (!s) return;
    free(s->slot_off);
    free(s->planes);
    free(s->empty);
    memset(s, 0, sizeof *s);
}

pcanbnn_status_t ham_slices_build(ham_slices_t *s, const void *codes, const uint32_t *off, size_t n_images,
                                  unsigned bits, unsigned vw, unsigned npl, int threads)
{
    memset(s, 0, sizeof *s);
    const size_t lanes = 32u * vw;
    const size_t nb = (n_images + lanes - 1) / lanes;
    s->bits = bits;
    s->vw = vw;
    s->npl = npl;
    s->n_images = n_images;
    s->n_blocks = nb;
    s->slot_off = malloc((nb + 1) * sizeof *s->slot_off);
    s->empty = calloc(nb * vw, sizeof *s->empty);
    if (!s->slot_off || !s->empty) goto oom;
    /* slots of a block: the largest code count among its images */
    s->slot_off[0] = 0;
    for (size_t b = 0; b < nb; b++) {
        uint32_t mx = 0;
        size_t j1 = (b + 1) * lanes < n_images ? (b + 1) * lanes : n_images;
        for (size_t j = b * lanes; j < j1; j++) {
            uint32_t c = off[j + 1] - off[j];
            if (c > mx) mx = c;
            if (c == 0) s->empty[b * vw + (j - b * lanes) / 32] |= 1u << ((j - b * lanes) % 32);
        }
        if ((uint64_t)s->slot_off[b] + mx > UINT32_MAX) {
            ham_slices_release(s);
            return err_set(PCANBNN_ERR_UNSUPPORTED, "hamming: more than 2^32 padded slots in the bit-sliced layout");
        }
        s->slot_off[b + 1] = s->slot_off[b] + mx;
    }
    s->n_slots = s->slot_off[nb];
    /* at least one slot, so that a database of empty images still has a (zero) plane buffer to upload */
    size_t bytes = ((s->n_slots ? s->n_slots : 1) * bits * npl * vw * sizeof(uint32_t) + 63) / 64 * 64;
    s->planes = aligned_alloc(64, bytes);
    if (!s->planes) goto oom;
    memset(s->planes, 0, bytes);
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads)
    for (size_t b = 0; b < nb; b++) {
        size_t j1 = (b + 1) * lanes < n_images ? (b + 1) * lanes : n_images;
        uint32_t ns = s->slot_off[b + 1] - s->slot_off[b];
        uint32_t *blk = s->planes + (size_t)s->slot_off[b] * bits * npl * vw;
        for (size_t j = b * lanes; j < j1; j++) {
            size_t lane = j - b * lanes;
            uint32_t cnt = off[j + 1] - off[j];
            if (cnt == 0) continue; /* lanes of empty images: any bits; the sentinels are written for them */
            const uint32_t w = (uint32_t)(lane / 32), bit = 1u << (lane % 32);
            for (uint32_t k = 0; k < ns; k++) {
                /* an image with fewer codes than the block's slots repeats its first code */
                uint64_t c = code_at(codes, bits, off[j] + (k < cnt ? k : 0));
                uint32_t *sl = blk + (size_t)k * bits * npl * vw;
                for (unsigned t = 0; t < bits; t++) {
                    if ((c >> t) & 1) sl[t * npl * vw + w] |= bit;      /* the bit */
                    else if (npl == 2) sl[(t * 2 + 1) * vw + w] |= bit; /* its complement */
                }
            }
        }
    }
    return PCANBNN_OK;
oom:
    ham_slices_release(s);
    return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "hamming: out of memory for the bit-sliced layout of %zu images",
                   n_images);
}

void host_hamming_release(host_hamming_t *h)
{
    if (!h) return;
    free(h->slot_off);
    free(h->codes);
    free(h->empty);
    ham_slices_release(&h->sl);
    memset(h, 0, sizeof *h);
}

pcanbnn_status_t host_hamming_init(host_hamming_t *h, const void *codes, const uint32_t *off, size_t n_images,
                                   unsigned bits, int threads)
{
    memset(h, 0, sizeof *h);
    h->bits = bits;
#ifdef HAM_AVX512
#ifdef HAM_BITALG
    h->width = bits <= 16 ? 2 : bits <= 32 ? 4 : 8;
#else
    h->width = bits <= 32 ? 4 : 8;
#endif
#else
    h->width = bits <= 16 ? 2 : bits <= 32 ? 4 : 8;
#endif
    h->n_images = n_images;
    h->n_codes = off[n_images];
#ifdef HAM_AVX512
    if (HAM_SLICED(bits)) {
        h->sliced = 1;
        /* complement planes (no XOR) while the layout stays cache-sized; past that a call streams the whole
         * database and the XOR variant's half-size planes win (as in src/cl/cl_hamming.c) */
        const unsigned npl = (double)off[n_images] * bits * 2 / 8 <= (double)HAM_COMPL_MAX_BYTES ? 2 : 1;
        return ham_slices_build(&h->sl, codes, off, n_images, bits, 16, npl, threads);
    }
#endif
    const size_t nb = (n_images + L - 1) / L;
    h->n_blocks = nb;
    h->slot_off = malloc((nb + 1) * sizeof *h->slot_off);
    h->empty = calloc(nb ? nb : 1, sizeof *h->empty);
    if (!h->slot_off || !h->empty) goto oom;
    h->slot_off[0] = 0;
    for (size_t b = 0; b < nb; b++) {
        uint32_t mx = 0;
        size_t j1 = (b + 1) * L < n_images ? (b + 1) * L : n_images;
        for (size_t j = b * L; j < j1; j++) {
            uint32_t c = off[j + 1] - off[j];
            if (c > mx) mx = c;
            if (!c) h->empty[b] |= 1u << (j - b * L);
        }
        if ((uint64_t)h->slot_off[b] + mx > UINT32_MAX) {
            host_hamming_release(h);
            return err_set(PCANBNN_ERR_UNSUPPORTED, "hamming: more than 2^32 padded slots");
        }
        h->slot_off[b + 1] = h->slot_off[b] + mx;
    }
    size_t bytes = ((size_t)h->slot_off[nb] * L * h->width + 63) / 64 * 64;
    h->codes = aligned_alloc(64, bytes ? bytes : 64);
    if (!h->codes) goto oom;
    memset(h->codes, 0, bytes ? bytes : 64);
    const unsigned w = h->width;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t b = 0; b < nb; b++) {
        size_t j1 = (b + 1) * L < n_images ? (b + 1) * L : n_images;
        uint32_t s0 = h->slot_off[b], ns = h->slot_off[b + 1] - s0;
        for (size_t j = b * L; j < j1; j++) {
            uint32_t cnt = off[j + 1] - off[j];
            if (!cnt) continue;
            for (uint32_t k = 0; k < ns; k++) {
                uint64_t c = code_at(codes, bits, off[j] + (k < cnt ? k : 0));
                size_t at = ((size_t)(s0 + k)) * L + (j - b * L);
                if (w == 2) ((uint16_t *)h->codes)[at] = (uint16_t)c;
                else if (w == 4) ((uint32_t *)h->codes)[at] = (uint32_t)c;
                else ((uint64_t *)h->codes)[at] = c;
            }
        }
    }
    return PCANBNN_OK;
oom:
    host_hamming_release(h);
    return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "hamming: out of memory for a database of %zu images", n_images);
}

const char *host_hamming_variant(const host_hamming_t *h)
{
#ifdef HAM_AVX512
    if (h->sliced) return "avx512-bitsliced";
    return h->width == 2 ? "avx512-vpopcntw" : h->width == 4 ? "avx512-vpopcntd" : "avx512-vpopcntq";
#else
    (void)h;
    return "portable";
#endif
}

/* One (query, block) pair. The output pointers are already offset to the block's first image: sc = scores row,
 * mn = minima row of the query's first code (NULL when not wanted), both with row stride n_images; nl = valid
 * lanes (images) in this block. */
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

#ifdef HAM_AVX512
#ifdef HAM_BITALG
static void blk_u16(const blk_args_t *A)
{
    const __m512i *G = (const __m512i *)A->g;
    const __m512i rr = _mm512_set1_epi16((short)A->r), big = _mm512_set1_epi16(255);
    const __mmask32 emp = A->empty;
    const __mmask32 valid = A->nl >= 32 ? 0xffffffffu : ((1u << A->nl) - 1u);
    __m512i acc = _mm512_setzero_si512();
    for (uint32_t a = 0; a < A->na; a++) {
        const __m512i qv = _mm512_set1_epi16((short)A->q[a]);
        __m512i m = big;
        for (uint32_t k = 0; k < A->ns; k++)
            m = _mm512_min_epu16(m, _mm512_popcnt_epi16(_mm512_xor_si512(_mm512_load_si512(G + k), qv)));
        m = _mm512_subs_epu16(m, rr); /* max(0, min − r) */
        acc = _mm512_add_epi16(acc, m);
        if (A->mn) {
            __m256i b8 = _mm512_cvtepi16_epi8(_mm512_mask_mov_epi16(m, emp, big));
            _mm256_mask_storeu_epi8(A->mn + (size_t)a * A->stride, valid, b8);
        }
    }
    const __m512i all = _mm512_set1_epi32(-1);
    __m512i lo = _mm512_cvtepu16_epi32(_mm512_castsi512_si256(acc));
    __m512i hi = _mm512_cvtepu16_epi32(_mm512_extracti64x4_epi64(acc, 1));
    lo = _mm512_mask_mov_epi32(lo, (__mmask16)emp, all);
    hi = _mm512_mask_mov_epi32(hi, (__mmask16)(emp >> 16), all);
    _mm512_mask_storeu_epi32(A->sc, (__mmask16)valid, lo);
    _mm512_mask_storeu_epi32(A->sc + 16, (__mmask16)(valid >> 16), hi);
}
#endif

static void blk_u32(const blk_args_t *A)
{
    const __m512i *G = (const __m512i *)A->g;
    const __m512i rr = _mm512_set1_epi32((int)A->r), big = _mm512_set1_epi32(255);
    const __mmask16 e0 = (__mmask16)A->empty, e1 = (__mmask16)(A->empty >> 16);
    const uint32_t valid = A->nl >= 32 ? 0xffffffffu : ((1u << A->nl) - 1u);
    const __mmask16 v0 = (__mmask16)valid, v1 = (__mmask16)(valid >> 16);
    __m512i acc0 = _mm512_setzero_si512(), acc1 = acc0;
    for (uint32_t a = 0; a < A->na; a++) {
        const __m512i qv = _mm512_set1_epi32((int)A->q[a]);
        __m512i m0 = big, m1 = big;
        for (uint32_t k = 0; k < A->ns; k++) {
            m0 = _mm512_min_epu32(m0, _mm512_popcnt_epi32(_mm512_xor_si512(_mm512_load_si512(G + 2 * k), qv)));
            m1 = _mm512_min_epu32(m1, _mm512_popcnt_epi32(_mm512_xor_si512(_mm512_load_si512(G + 2 * k + 1), qv)));
        }
        m0 = _mm512_sub_epi32(m0, _mm512_min_epu32(m0, rr));
        m1 = _mm512_sub_epi32(m1, _mm512_min_epu32(m1, rr));
        acc0 = _mm512_add_epi32(acc0, m0);
        acc1 = _mm512_add_epi32(acc1, m1);
        if (A->mn) {
            uint8_t *o = A->mn + (size_t)a * A->stride;
            _mm_mask_storeu_epi8(o, v0, _mm512_cvtepi32_epi8(_mm512_mask_mov_epi32(m0, e0, big)));
            _mm_mask_storeu_epi8(o + 16, v1, _mm512_cvtepi32_epi8(_mm512_mask_mov_epi32(m1, e1, big)));
        }
    }
    const __m512i all = _mm512_set1_epi32(-1);
    _mm512_mask_storeu_epi32(A->sc, v0, _mm512_mask_mov_epi32(acc0, e0, all));
    _mm512_mask_storeu_epi32(A->sc + 16, v1, _mm512_mask_mov_epi32(acc1, e1, all));
}

static void blk_u64(const blk_args_t *A)
{
    const __m512i *G = (const __m512i *)A->g;
    const __m512i rr = _mm512_set1_epi64((long long)A->r), big = _mm512_set1_epi64(255);
    const uint32_t valid = A->nl >= 32 ? 0xffffffffu : ((1u << A->nl) - 1u);
    __m512i acc[4] = {_mm512_setzero_si512(), _mm512_setzero_si512(), _mm512_setzero_si512(),
                      _mm512_setzero_si512()};
    for (uint32_t a = 0; a < A->na; a++) {
        const __m512i qv = _mm512_set1_epi64((long long)A->q[a]);
        __m512i m[4] = {big, big, big, big};
        for (uint32_t k = 0; k < A->ns; k++)
            for (int v = 0; v < 4; v++)
                m[v] = _mm512_min_epu64(m[v],
                                        _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_load_si512(G + 4 * k + v), qv)));
        for (int v = 0; v < 4; v++) {
            m[v] = _mm512_sub_epi64(m[v], _mm512_min_epu64(m[v], rr));
            acc[v] = _mm512_add_epi64(acc[v], m[v]);
            if (A->mn) {
                __m128i b8 = _mm512_cvtepi64_epi8(_mm512_mask_mov_epi64(m[v], (__mmask8)(A->empty >> (8 * v)), big));
                _mm_mask_storeu_epi8(A->mn + (size_t)a * A->stride + 8 * v, (__mmask16)((valid >> (8 * v)) & 0xff),
                                     b8);
            }
        }
    }
    for (int v = 0; v < 4; v++) {
        __m256i s = _mm512_cvtepi64_epi32(acc[v]);
        s = _mm256_mask_mov_epi32(s, (__mmask8)(A->empty >> (8 * v)), _mm256_set1_epi32(-1));
        _mm256_mask_storeu_epi32(A->sc + 8 * v, (__mmask8)(valid >> (8 * v)), s);
    }
}
#endif

/* Portable loop over the same layout (any width); compilers vectorise the lane loops. */
#define BLK_PORTABLE(NAME, T)                                                                     \
    static void NAME(const blk_args_t *A)                                                         \
    {                                                                                             \
        const T *G = (const T *)A->g;                                                             \
        uint32_t acc[L] = {0};                                                                    \
        for (uint32_t a = 0; a < A->na; a++) {                                                    \
            const T qv = (T)A->q[a];                                                              \
            uint32_t m[L];                                                                        \
            for (int l = 0; l < L; l++) m[l] = 255;                                               \
            for (uint32_t k = 0; k < A->ns; k++)                                                  \
                for (int l = 0; l < L; l++) {                                                     \
                    uint32_t d = (uint32_t)__builtin_popcountll((unsigned long long)(G[k * L + l] ^ qv)); \
                    m[l] = d < m[l] ? d : m[l];                                                   \
                }                                                                                 \
            for (int l = 0; l < L; l++) {                                                         \
                m[l] = m[l] > A->r ? m[l] - A->r : 0;                                             \
                acc[l] += m[l];                                                                   \
            }                                                                                     \
            if (A->mn)                                                                            \
                for (unsigned l = 0; l < A->nl; l++)                                              \
                    A->mn[(size_t)a * A->stride + l] =                                            \
                        (uint8_t)(((A->empty >> l) & 1u) ? PCANBNN_MIN_EMPTY : m[l]);             \
        }                                                                                         \
        for (unsigned l = 0; l < A->nl; l++) A->sc[l] = ((A->empty >> l) & 1u) ? PCANBNN_SCORE_EMPTY : acc[l]; \
    }
BLK_PORTABLE(blk_p16, uint16_t)
BLK_PORTABLE(blk_p32, uint32_t)
BLK_PORTABLE(blk_p64, uint64_t)

#ifdef HAM_AVX512
/* ---- bit-sliced path (AVX-512, HAM_SLICED bits): the scheme of kernels/hamming.cl with intrinsics ---- */
#define T3(a, b, c, imm) _mm512_ternarylogic_epi32((a), (b), (c), (imm))
#define SL_LANES 512

/* d = popcount(g XOR q) per lane, Harley–Seal over pairs of planes (see count_bits in kernels/hamming.cl); qo[t]
 * picks plane t or its complement. Every branch depends on BITS and loop constants only. */
static inline __attribute__((always_inline)) void sl_count(__m512i *c, const __m512i *g, const uint32_t *qo,
                                                           const int BITS, const int DW, const int COMPL)
{
    /* plane t of the XOR: with complements qo[t] indexes it, else qo[t] is the query bit as a mask */
#define SL_PLANE(t)                                      \
    (COMPL ? _mm512_load_si512(g + qo[t])               \
           : _mm512_xor_si512(_mm512_load_si512(g + (t)), _mm512_set1_epi32((int)qo[t])))
    __m512i pend[8];
#pragma GCC unroll 8
    for (int l = 0; l < DW; l++) c[l] = pend[l] = _mm512_setzero_si512();
#pragma GCC unroll 32
    for (int p = 0; p < BITS / 2; p++) {
        const __m512i a = SL_PLANE(2 * p), b = SL_PLANE(2 * p + 1);
        __m512i carry;
        if (p == 0) {
            carry = _mm512_and_si512(a, b);
            c[0] = _mm512_xor_si512(a, b);
        } else {
            carry = T3(a, b, c[0], 0xe8);
            c[0] = T3(a, b, c[0], 0x96);
        }
#pragma GCC unroll 8
        for (int l = 1; l < DW; l++) {
            if (((p + 1) & ((1 << (l - 1)) - 1)) != 0) break;
            if ((((p + 1) >> (l - 1)) & 1) != 0) {
                pend[l] = carry;
                break;
            }
            if (p + 1 == (1 << l)) {
                const __m512i t = _mm512_and_si512(pend[l], carry);
                c[l] = _mm512_xor_si512(pend[l], carry);
                carry = t;
            } else {
                const __m512i t = T3(pend[l], carry, c[l], 0xe8);
                c[l] = T3(pend[l], carry, c[l], 0x96);
                carry = t;
            }
        }
    }
    if (BITS % 2) {
        __m512i v = SL_PLANE(BITS - 1);
#pragma GCC unroll 8
        for (int k = 0; k < DW; k++) {
            const __m512i t = _mm512_and_si512(c[k], v);
            c[k] = _mm512_xor_si512(c[k], v);
            v = t;
        }
    }
#pragma GCC unroll 8
    for (int l = 1; l < DW; l++)
        if ((((BITS / 2) >> (l - 1)) & 1) != 0) {
            __m512i v = pend[l];
#pragma GCC unroll 8
            for (int k = l; k < DW; k++) {
                const __m512i t = _mm512_and_si512(c[k], v);
                c[k] = _mm512_xor_si512(c[k], v);
                v = t;
            }
        }
}

#undef SL_PLANE

typedef struct sl_args {
    const __m512i *blk; /* the block's first slot */
    uint32_t ns;
    const uint32_t *empty; /* 16 words */
    const uint64_t *q;
    uint32_t na;
    unsigned r;
    uint32_t *sc;
    uint8_t *mn;
    size_t stride;
    unsigned nl;
} sl_args_t;

static inline __attribute__((always_inline)) void sl_block(const sl_args_t *A, const int BITS, const int COMPL)
{
    const int DW = 32 - __builtin_clz((unsigned)BITS), SW = DW + 5;
    __m512i S[12];
#pragma GCC unroll 12
    for (int k = 0; k < SW; k++) S[k] = _mm512_setzero_si512();
    const __m512i ones = _mm512_set1_epi32(-1);
    for (uint32_t a = 0; a < A->na; a++) {
        uint32_t qo[32];
        for (int t = 0; t < BITS; t++) {
            const uint32_t bit = (uint32_t)((A->q[a] >> t) & 1u);
            qo[t] = COMPL ? 2u * (uint32_t)t + bit : 0u - bit;
        }
        __m512i m[7];
#pragma GCC unroll 7
        for (int k = 0; k < DW; k++) m[k] = ones;
        for (uint32_t s = 0; s < A->ns; s++) {
            __m512i d[7];
            sl_count(d, A->blk + (size_t)s * BITS * (1 + COMPL), qo, BITS, DW, COMPL);
            __m512i br = _mm512_setzero_si512();
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) br = T3(d[k], m[k], br, 0x8e); /* borrow of d − m: d < m */
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) m[k] = T3(br, d[k], m[k], 0xca);
        }
        if (A->r >> DW) {
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) m[k] = _mm512_setzero_si512();
        } else if (A->r) { /* m ← max(0, m − r) */
            __m512i br = _mm512_setzero_si512(), diff[7];
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) {
                const __m512i rk = (A->r >> k) & 1u ? ones : _mm512_setzero_si512();
                diff[k] = T3(m[k], rk, br, 0x96);
                br = T3(m[k], rk, br, 0x8e);
            }
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) m[k] = _mm512_andnot_si512(br, diff[k]);
        }
        {
            __m512i cy = _mm512_setzero_si512();
#pragma GCC unroll 12
            for (int k = 0; k < SW; k++) {
                if (k < DW) {
                    const __m512i t = T3(S[k], m[k], cy, 0xe8);
                    S[k] = T3(S[k], m[k], cy, 0x96);
                    cy = t;
                } else {
                    const __m512i t = _mm512_and_si512(S[k], cy);
                    S[k] = _mm512_xor_si512(S[k], cy);
                    cy = t;
                }
            }
        }
        if (A->mn) { /* un-slice 64 lanes at a time into bytes: lane bit k of plane k adds 2^k */
            uint64_t w[7][8];
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) _mm512_storeu_si512(w[k], m[k]);
            const uint64_t *e64 = (const uint64_t *)A->empty;
            uint8_t *o = A->mn + (size_t)a * A->stride;
            for (unsigned g = 0; g * 64 < A->nl; g++) {
                __m512i v = _mm512_setzero_si512();
                for (int k = 0; k < DW; k++) v = _mm512_mask_add_epi8(v, w[k][g], v, _mm512_set1_epi8((char)(1 << k)));
                v = _mm512_mask_mov_epi8(v, e64[g], _mm512_set1_epi8((char)PCANBNN_MIN_EMPTY));
                const unsigned left = A->nl - g * 64;
                _mm512_mask_storeu_epi8(o + g * 64, left >= 64 ? ~0ull : (1ull << left) - 1, v);
            }
        }
    }
    uint32_t w[12][16];
#pragma GCC unroll 12
    for (int k = 0; k < SW; k++) _mm512_storeu_si512(w[k], S[k]);
    const __m512i empty_score = _mm512_set1_epi32(-1);
    for (unsigned g = 0; g * 16 < A->nl; g++) {
        __m512i v = _mm512_setzero_si512();
        const unsigned word = g / 2, shift = (g % 2) * 16;
        for (int k = 0; k < SW; k++)
            v = _mm512_mask_add_epi32(v, (__mmask16)(w[k][word] >> shift), v, _mm512_set1_epi32(1 << k));
        v = _mm512_mask_mov_epi32(v, (__mmask16)(A->empty[word] >> shift), empty_score);
        const unsigned left = A->nl - g * 16;
        _mm512_mask_storeu_epi32(A->sc + g * 16, left >= 16 ? 0xffff : (__mmask16)((1u << left) - 1), v);
    }
}

#define SL_INST(B)                                                                  \
    static void sl_block_##B(const sl_args_t *A) { sl_block(A, B, 1); }              \
    static void sl_block_x##B(const sl_args_t *A) { sl_block(A, B, 0); }
SL_INST(1) SL_INST(2) SL_INST(3) SL_INST(4) SL_INST(5) SL_INST(6) SL_INST(7) SL_INST(8) SL_INST(9) SL_INST(10)
SL_INST(11) SL_INST(12) SL_INST(13) SL_INST(14) SL_INST(17) SL_INST(18) SL_INST(19) SL_INST(20) SL_INST(21)
SL_INST(22) SL_INST(23) SL_INST(24) SL_INST(25) SL_INST(26)
/* [bits][complement planes] */
#define SL_PAIR(B) {sl_block_x##B, sl_block_##B}
static void (*const sl_blocks[27][2])(const sl_args_t *) = {
    {NULL, NULL}, SL_PAIR(1),  SL_PAIR(2),  SL_PAIR(3),  SL_PAIR(4),  SL_PAIR(5),  SL_PAIR(6),
    SL_PAIR(7),   SL_PAIR(8),  SL_PAIR(9),  SL_PAIR(10), SL_PAIR(11), SL_PAIR(12), SL_PAIR(13),
    SL_PAIR(14),  {NULL, NULL}, {NULL, NULL}, SL_PAIR(17), SL_PAIR(18), SL_PAIR(19), SL_PAIR(20),
    SL_PAIR(21),  SL_PAIR(22), SL_PAIR(23), SL_PAIR(24), SL_PAIR(25), SL_PAIR(26)};

static void sl_scores(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
                      size_t a_first, const uint32_t *q_off, size_t nq, unsigned r, int threads)
{
    const ham_slices_t *sl = &h->sl;
    void (*fn)(const sl_args_t *) = sl_blocks[h->bits][sl->npl == 2];
    const size_t nb = sl->n_blocks, n = h->n_images;
    const size_t nqg = (nq + QG - 1) / QG, ntask = nqg * nb;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (size_t t = 0; t < ntask; t++) {
        const size_t b = t % nb, qg = t / nb;
        const size_t i1 = (qg + 1) * QG < nq ? (qg + 1) * QG : nq;
        sl_args_t A;
        A.blk = (const __m512i *)sl->planes + (size_t)sl->slot_off[b] * h->bits * sl->npl;
        A.ns = sl->slot_off[b + 1] - sl->slot_off[b];
        A.empty = sl->empty + b * 16;
        A.r = r;
        A.stride = n;
        A.nl = (unsigned)((b + 1) * SL_LANES <= n ? SL_LANES : n - b * SL_LANES);
        for (size_t i = qg * QG; i < i1; i++) {
            A.na = q_off[i + 1] - q_off[i];
            A.q = q64 + (q_off[i] - a_first);
            A.sc = scores + i * n + b * SL_LANES;
            A.mn = minima ? minima + (size_t)q_off[i] * n + b * SL_LANES : NULL;
            fn(&A);
        }
    }
}
#endif

void host_hamming_scores(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const void *q_codes,
                         const uint32_t *q_off, size_t nq, unsigned radius, int threads)
{
    /* One more thread only per HAM_PAIRS_PER_THREAD pairs (~0.1 ms of work on one core): a small call is done
     * before a second thread would even start, and on a loaded machine the region's closing barrier would wait
     * for that thread's next time slice (measured: 10^4 images × 1 query took 16 ms with 2 threads under load,
     * against 0.1 ms of work). */
    {
        const double pairs = (double)(q_off[nq] - q_off[0]) * (double)h->n_codes;
        const double want = pairs / HAM_PAIRS_PER_THREAD;
        if (want < threads) threads = want < 1 ? 1 : (int)want;
    }
    void (*fn)(const blk_args_t *);
#ifdef HAM_AVX512
#ifdef HAM_BITALG
    fn = h->width == 2 ? blk_u16 : h->width == 4 ? blk_u32 : blk_u64;
#else
    fn = h->width == 4 ? blk_u32 : blk_u64;
#endif
#else
    fn = h->width == 2 ? blk_p16 : h->width == 4 ? blk_p32 : blk_p64;
#endif
    (void)blk_p16;
    (void)blk_p32;
    (void)blk_p64;
    /* query codes as 64-bit words, so that the block loops need not know the caller's word type */
    size_t a_first = q_off[0], n_q_codes = q_off[nq] - a_first;
    uint64_t qbuf[256];
    uint64_t *q64 = n_q_codes <= 256 ? qbuf : malloc(n_q_codes * sizeof *q64);
    int own = q64 != qbuf;
    if (!q64) {
        /* fall back to converting per query (no allocation): rare, only under memory pressure */
        own = 0;
    }
    if (q64)
        for (size_t a = 0; a < n_q_codes; a++) q64[a] = code_at(q_codes, h->bits, a_first + a);
    const unsigned r = radius > 255 ? 255 : radius;
#ifdef HAM_AVX512
    if (h->sliced) {
        if (!q64) { /* under memory pressure: one query at a time through the stack buffer */
            for (size_t i = 0; i < nq; i++) {
                uint32_t qo1[2] = {0, q_off[i + 1] - q_off[i]};
                for (uint32_t a = 0; a < qo1[1]; a++) qbuf[a] = code_at(q_codes, h->bits, q_off[i] + a);
                sl_scores(h, scores + i * h->n_images, minima ? minima + (size_t)q_off[i] * h->n_images : NULL, qbuf,
                          0, qo1, 1, r, threads);
            }
        } else {
            sl_scores(h, scores, minima, q64, a_first, q_off, nq, r, threads);
        }
        if (own) free(q64);
        return;
    }
#endif
    const size_t nb = h->n_blocks, n = h->n_images;
    const size_t nqg = (nq + QG - 1) / QG, nbc = (nb + BC - 1) / BC, ntask = nqg * nbc;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (size_t t = 0; t < ntask; t++) {
        const size_t bc = t % nbc, qg = t / nbc;
        const size_t b1 = (bc + 1) * BC < nb ? (bc + 1) * BC : nb;
        const size_t i1 = (qg + 1) * QG < nq ? (qg + 1) * QG : nq;
        uint64_t qloc[32];
        for (size_t b = bc * BC; b < b1; b++) {
            blk_args_t A;
            A.g = (const char *)h->codes + (size_t)h->slot_off[b] * L * h->width;
            A.ns = h->slot_off[b + 1] - h->slot_off[b];
            A.empty = h->empty[b];
            A.r = r;
            A.stride = n;
            A.nl = (unsigned)((b + 1) * L <= n ? L : n - b * L);
            for (size_t i = qg * QG; i < i1; i++) {
                A.na = q_off[i + 1] - q_off[i];
                if (q64) {
                    A.q = q64 + (q_off[i] - a_first);
                } else {
                    for (uint32_t a = 0; a < A.na; a++) qloc[a] = code_at(q_codes, h->bits, q_off[i] + a);
                    A.q = qloc;
                }
                A.sc = scores + i * n + b * L;
                A.mn = minima ? minima + (size_t)q_off[i] * n + b * L : NULL;
                fn(&A);
            }
        }
    }
    if (own) free(q64);
}
