/* hamming.c — host twin of kernels/hamming.cl (the layouts are described in hamming.h): layout building, the
 * per-level choice of inner loop (host/cpu.h), the portable popcount loop, and the 128-lane SSE2 instance of the
 * generic bit-sliced scheme that serves x86-64's portable level. */
#include "host/hamming.h"

#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "host/cpu.h"
#include "host/ham_impl.h"

/* Code lengths served by the bit-sliced path on AVX-512. Its cost grows with the bits (~2.5 vpternlogd per bit and
 * 512 pairs) while vpopcntw (≤ 16 bits, 32 pairs per 3 instructions) and vpopcntd (≤ 32, 16 pairs per 3) do not:
 * one thread, 21 × 21 codes, 10^5 images, pairs/s: 12 bits 6.1e10 sliced / 4.9e10 vpopcntw, 16 bits 4.6e10 /
 * 4.8e10, 20 bits 3.9e10 / 2.6e10 (vpopcntd), 32 bits 1.8e10 / 2.6e10. So: sliced for 1 .. 14 and 17 .. 26. The
 * levels without a vector popcount (SSE2, AVX2, NEON) use the sliced scheme for every length. */
#define HAM_SLICED(bits) ((bits) <= 14 || ((bits) >= 17 && (bits) <= 26))

#define HAM_PAIRS_PER_THREAD 4e6
#define HAM_COMPL_MAX_BYTES ((size_t)16 << 20)

#define L HOST_HAM_LANES
#define QG HAM_QG
#define BC HAM_BC

/* byte i of entry x = bit i of x (little-endian bytes, as the planes' lanes are numbered) */
#define SP1(x) ((uint64_t)((x) & 1) | (uint64_t)(((x) >> 1) & 1) << 8 | (uint64_t)(((x) >> 2) & 1) << 16 |     \
                (uint64_t)(((x) >> 3) & 1) << 24 | (uint64_t)(((x) >> 4) & 1) << 32 |                          \
                (uint64_t)(((x) >> 5) & 1) << 40 | (uint64_t)(((x) >> 6) & 1) << 48 | (uint64_t)(((x) >> 7) & 1) << 56)
#define SP4(x) SP1(x), SP1((x) + 1), SP1((x) + 2), SP1((x) + 3)
#define SP16(x) SP4(x), SP4((x) + 4), SP4((x) + 8), SP4((x) + 12)
#define SP64(x) SP16(x), SP16((x) + 16), SP16((x) + 32), SP16((x) + 48)
const uint64_t ham_spread8[256] = {SP64(0), SP64(64), SP64(128), SP64(192)};
#undef SP1
#undef SP4
#undef SP16
#undef SP64

static uint64_t code_at(const void *codes, unsigned bits, size_t i)

{
    return bits <= 32 ? ((const uint32_t *)codes)[i] : ((const uint64_t *)codes)[i];
}

void ham_slices_release(ham_slices_t *s)
{
    if (!s) return;
    if (!s->borrowed) {
        free(s->slot_off);
        free(s->planes);
        free(s->empty);
    }
    memset(s, 0, sizeof *s);
}

unsigned ham_slices_npl(size_t n_codes, unsigned bits)
{
    return (double)n_codes * bits * 2 / 8 <= (double)HAM_COMPL_MAX_BYTES ? 2u : 1u;
}

size_t ham_slices_plane_words(const ham_slices_t *s)
{
    return (s->n_slots ? s->n_slots : 1) * s->bits * s->npl * s->vw;
}

size_t ham_slices_check(const ham_slices_t *s, const uint32_t *off, size_t n_images)
{
    const size_t lanes = 32u * s->vw;
    if (s->slot_off[0] != 0) return 1;
    for (size_t b = 0; b < s->n_blocks; b++) {
        uint32_t mx = 0;
        size_t j1 = (b + 1) * lanes < n_images ? (b + 1) * lanes : n_images;
        uint32_t e[64] = {0};
        for (size_t j = b * lanes; j < j1; j++) {
            uint32_t c = off[j + 1] - off[j];
            if (c > mx) mx = c;
            if (c == 0) e[(j - b * lanes) / 32] |= 1u << ((j - b * lanes) % 32);
        }
        if (s->slot_off[b + 1] < s->slot_off[b] || s->slot_off[b + 1] - s->slot_off[b] != mx) return b + 1;
        if (memcmp(e, s->empty + b * s->vw, s->vw * sizeof *e) != 0) return b + 1;
    }
    return s->slot_off[s->n_blocks] == s->n_slots ? 0 : s->n_blocks;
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
    const host_isa_t lv = host_cpu_level();
    h->level = (int)lv;
    h->width = bits <= 16 ? 2 : bits <= 32 ? 4 : 8;
    h->n_images = n_images;
    h->n_codes = off[n_images];
    /* 32-bit words per sliced vector: 16 (512 lanes, AVX-512), 8 (AVX2), 4 (SSE2, NEON); 0: slot-major layout */
    if (host_hamming_uses_slices(bits)) {
        h->sliced = 1;
        /* complement planes (no XOR) while the layout stays cache-sized; past that a call streams the whole
         * database and the XOR variant's half-size planes win (as in src/cl/cl_hamming.c) */
        return ham_slices_build(&h->sl, codes, off, n_images, bits, HAM_STORE_VW, ham_slices_npl(off[n_images], bits),
                                threads);
    }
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

int host_hamming_uses_slices(unsigned bits)
{
    const host_isa_t lv = host_cpu_level();
    if (lv == HOST_ISA_AVX512) return HAM_SLICED(bits);
    if (lv == HOST_ISA_AVX2 || lv == HOST_ISA_NEON) return 1;
#if defined(__x86_64__)
    if (lv == HOST_ISA_PORTABLE) return 1;
#endif
    return 0;
}

pcanbnn_status_t host_hamming_init_sliced(host_hamming_t *h, const ham_slices_t *lay, const void *codes,
                                          const uint32_t *off, size_t n_images, unsigned bits, int threads)
{
    if (!lay || !lay->planes || lay->vw != HAM_STORE_VW || lay->bits != bits || lay->n_images != n_images ||
        !host_hamming_uses_slices(bits))
        return host_hamming_init(h, codes, off, n_images, bits, threads);
    memset(h, 0, sizeof *h);
    h->bits = bits;
    h->level = (int)host_cpu_level();
    h->width = bits <= 16 ? 2 : bits <= 32 ? 4 : 8;
    h->n_images = n_images;
    h->n_codes = off[n_images];
    h->sliced = 1;
    h->sl = *lay;
    h->sl.borrowed = 1;
    return PCANBNN_OK;
}

const char *host_hamming_variant(const host_hamming_t *h)
{
    switch (h->level) {
    case HOST_ISA_AVX512:
        if (h->sliced) return "avx512-bitsliced";
        return h->width == 2 ? "avx512-vpopcntw" : h->width == 4 ? "avx512-vpopcntd" : "avx512-vpopcntq";
    case HOST_ISA_AVX2: return "avx2-bitsliced";
    case HOST_ISA_NEON: return "neon-bitsliced";
    default: return h->sliced ? "sse2-bitsliced" : "portable";
    }
}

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

#if defined(__x86_64__)
/* x86-64's portable level: the generic sliced scheme on SSE2, which every x86-64 CPU has */
#define SLG_VW 4
#define SLG_ENTRY ham_sse2_sliced
#include "host/ham_sliced.h"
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
    ham_blk_fn fn = h->width == 2 ? blk_p16 : h->width == 4 ? blk_p32 : blk_p64;
    ham_sliced_fn sfn = NULL;
    switch (h->level) {
#if defined(__x86_64__)
    case HOST_ISA_AVX512:
        if (h->sliced) sfn = ham_avx512_sliced;
        else fn = ham_avx512_blk(h->width);
        break;
    case HOST_ISA_AVX2: sfn = ham_avx2_sliced; break;
    case HOST_ISA_PORTABLE: sfn = h->sliced ? ham_sse2_sliced : NULL; break;
#endif
#if defined(__aarch64__)
    case HOST_ISA_NEON: sfn = ham_neon_sliced; break;
#endif
    default: break;
    }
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
    if (h->sliced && sfn) {
        if (!q64) { /* under memory pressure: one query at a time through the stack buffer */
            for (size_t i = 0; i < nq; i++) {
                uint32_t qo1[2] = {0, q_off[i + 1] - q_off[i]};
                for (uint32_t a = 0; a < qo1[1]; a++) qbuf[a] = code_at(q_codes, h->bits, q_off[i] + a);
                sfn(h, scores + i * h->n_images, minima ? minima + (size_t)q_off[i] * h->n_images : NULL, qbuf, 0, qo1,
                    1, r, threads);
            }
        } else {
            sfn(h, scores, minima, q64, a_first, q_off, nq, r, threads);
        }
        if (own) free(q64);
        return;
    }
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
