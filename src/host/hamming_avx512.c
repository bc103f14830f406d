/* hamming_avx512.c — the AVX-512 level of the Hamming host twin (see hamming.h): vpopcntw/d/q loops over the
 * slot-major layout and the 512-lane bit-sliced scheme of kernels/hamming.cl with intrinsics. Compiled for the
 * baseline like every file; the functions get their instruction set from the target pragma below and run only
 * when host_cpu_level() says the CPU has it (hamming.c asks). */
#include <stdint.h>
#include <string.h>

#include "host/ham_impl.h"

#if defined(__x86_64__)
#include <immintrin.h>

/* Everything below: AVX-512 F/BW/VL/VPOPCNTDQ/BITALG (the avx512 level of host/cpu.h). The headers above are
 * included first, so that nothing of theirs is compiled for these extensions. */
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512vpopcntdq,avx512bitalg,avx2,fma,popcnt,bmi2")

#define L HOST_HAM_LANES
#define QG HAM_QG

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

ham_blk_fn ham_avx512_blk(unsigned width) { return width == 2 ? blk_u16 : width == 4 ? blk_u32 : blk_u64; }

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

void ham_avx512_sliced(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64,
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

#pragma GCC pop_options
#endif
