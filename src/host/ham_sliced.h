/* ham_sliced.h — the bit-sliced Hamming scheme of kernels/hamming.cl written once with GCC vector extensions, for
 * the levels that have no vector popcount: included by hamming.c (SSE2, the x86-64 baseline), hamming_avx2.c (under
 * its AVX2 target pragma) and hamming_neon.c, each with its own vector width. Internal to src/host/.
 *
 * Before including, define
 *   SLG_VW       32-bit words per register vector (4: 128-bit registers, 8: 256-bit); the ham_slices_t it reads
 *                may store wider vectors (vw a multiple of SLG_VW: each stored vector is read as vw / SLG_VW
 *                register vectors, one lane group each);
 *   SLG_ENTRY    the name of the entry point (a ham_sliced_fn, see ham_impl.h);
 *   SLG_SEL(m, a, b)  optional: lane-wise m ? a : b on bits (default: b ^ (m & (a ^ b))).
 *
 * The layout is ham_slices_t: per slot, per code bit, one plane (and its complement when npl = 2) of 32 · vw lanes,
 * lane = image. Per block and query code the distances of all lanes are counted in DW = ⌊log2 bits⌋ + 1 bit planes
 * (a Harley–Seal carry-save tree over pairs of planes), the minimum over the block's slots is kept with a borrow
 * chain, the radius is subtracted with saturation and the sums over the query's codes (≤ 32 codes, so DW + 5
 * planes suffice) are accumulated the same way; only the final sums and minima are turned back into integers,
 * 8 lanes at a time through ham_spread8. Every count is exact, so every level gives the same numbers. The code
 * length is a compile-time constant of each instantiation (1 .. 64, with and without complement planes), so the
 * adder tree is straight-line code on registers. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "host/ham_impl.h"

typedef uint32_t slg_v __attribute__((vector_size(SLG_VW * 4), may_alias));

#define SLG_LANES (32 * SLG_VW)

#ifndef SLG_SEL
#define SLG_SEL(m, a, b) ((b) ^ ((m) & ((a) ^ (b))))
#endif
/* majority (carry of a full adder), sum bit, and the borrow of a − b − c */
#define SLG_MAJ(a, b, c) (((a) & (b)) | ((c) & ((a) ^ (b))))
#define SLG_XOR3(a, b, c) ((a) ^ (b) ^ (c))
#define SLG_BORROW(a, b, c) ((~(a) & ((b) | (c))) | ((b) & (c)))

/* plane t of g XOR q: the stored plane or its complement (qo[t] = its index), or the plane XOR the query bit
 * (qo[t] = 0 or all ones) */
static inline __attribute__((always_inline)) slg_v slg_plane(const slg_v *g, const uint32_t *qo, int t, int COMPL,
                                                             size_t sm)
{
    if (COMPL) return g[qo[t]];
    return g[(size_t)t * sm] ^ qo[t];
}

/* c[0 .. DW−1] = popcount(g XOR q) per lane; qo[t] picks plane t or its complement (COMPL), or is the query bit
 * as a 0 / all-ones mask. All branches depend on compile-time constants and loop counters only. */
static inline __attribute__((always_inline)) void slg_count(slg_v *c, const slg_v *g, const uint32_t *qo,
                                                            const int BITS, const int DW, const int COMPL, size_t sm)
{
#define SLG_PLANE(t) slg_plane(g, qo, (t), COMPL, sm)
    slg_v pend[8];
    const slg_v zero = {0};
#pragma GCC unroll 8
    for (int l = 0; l < DW; l++) c[l] = pend[l] = zero;
#pragma GCC unroll 32
    for (int p = 0; p < BITS / 2; p++) {
        const slg_v a = SLG_PLANE(2 * p), b = SLG_PLANE(2 * p + 1);
        slg_v carry;
        if (p == 0) {
            carry = a & b;
            c[0] = a ^ b;
        } else {
            carry = SLG_MAJ(a, b, c[0]);
            c[0] = SLG_XOR3(a, b, c[0]);
        }
        /* the carry of pair p goes up one level; every second carry of level l is added into level l */
#pragma GCC unroll 8
        for (int l = 1; l < DW; l++) {
            if (((p + 1) & ((1 << (l - 1)) - 1)) != 0) break;
            if ((((p + 1) >> (l - 1)) & 1) != 0) {
                pend[l] = carry;
                break;
            }
            if (p + 1 == (1 << l)) {
                const slg_v t = pend[l] & carry;
                c[l] = pend[l] ^ carry;
                carry = t;
            } else {
                const slg_v t = SLG_MAJ(pend[l], carry, c[l]);
                c[l] = SLG_XOR3(pend[l], carry, c[l]);
                carry = t;
            }
        }
    }
    if (BITS % 2) {
        slg_v v = SLG_PLANE(BITS - 1);
#pragma GCC unroll 8
        for (int k = 0; k < DW; k++) {
            const slg_v t = c[k] & v;
            c[k] ^= v;
            v = t;
        }
    }
    /* carries still pending at the end (pair counts that are not a power of two) */
#pragma GCC unroll 8
    for (int l = 1; l < DW; l++)
        if ((((BITS / 2) >> (l - 1)) & 1) != 0) {
            slg_v v = pend[l];
#pragma GCC unroll 8
            for (int k = l; k < DW; k++) {
                const slg_v t = c[k] & v;
                c[k] ^= v;
                v = t;
            }
        }
#undef SLG_PLANE
}

typedef struct slg_args {
    const slg_v *blk; /* the block's first slot, offset to this lane group's vector within a stored vector */
    size_t sm;        /* register vectors per stored vector (ham_slices_t.vw / SLG_VW) */
    uint32_t ns;
    const uint32_t *empty; /* SLG_VW words */
    const uint64_t *q;
    uint32_t na;
    unsigned r;
    uint32_t *sc;
    uint8_t *mn;
    size_t stride;
    unsigned nl;
} slg_args_t;

/* byte g (lanes 8g .. 8g+7) of plane word array w (SLG_VW words) */
#define SLG_BYTE(w, g) (((w)[(g) >> 2] >> (8 * ((g) & 3))) & 0xffu)

static inline __attribute__((always_inline)) void slg_block(const slg_args_t *A, const int BITS, const int COMPL)
{
    const int DW = 32 - __builtin_clz((unsigned)BITS), SW = DW + 5;
    const slg_v zero = {0}, ones = zero - 1u;
    slg_v S[12];
#pragma GCC unroll 12
    for (int k = 0; k < SW; k++) S[k] = zero;
    for (uint32_t a = 0; a < A->na; a++) {
        uint32_t qo[64];
        for (int t = 0; t < BITS; t++) {
            const uint32_t bit = (uint32_t)((A->q[a] >> t) & 1u);
            qo[t] = COMPL ? (2u * (uint32_t)t + bit) * (uint32_t)A->sm : 0u - bit;
        }
        slg_v m[7];
#pragma GCC unroll 7
        for (int k = 0; k < DW; k++) m[k] = ones;
        for (uint32_t s = 0; s < A->ns; s++) {
            slg_v d[7];
            slg_count(d, A->blk + (size_t)s * BITS * (1 + COMPL) * A->sm, qo, BITS, DW, COMPL, A->sm);
            slg_v br = zero; /* borrow of d − m, i.e. d < m after the last bit */
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) br = SLG_BORROW(d[k], m[k], br);
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) m[k] = SLG_SEL(br, d[k], m[k]);
        }
        if (A->r >> DW) {
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) m[k] = zero;
        } else if (A->r) { /* m ← max(0, m − r) */
            slg_v br = zero, diff[7];
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) {
                const slg_v rk = (A->r >> k) & 1u ? ones : zero;
                diff[k] = SLG_XOR3(m[k], rk, br);
                br = SLG_BORROW(m[k], rk, br);
            }
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) m[k] = ~br & diff[k];
        }
        {
            slg_v cy = zero;
#pragma GCC unroll 12
            for (int k = 0; k < SW; k++) {
                if (k < DW) {
                    const slg_v t = SLG_MAJ(S[k], m[k], cy);
                    S[k] = SLG_XOR3(S[k], m[k], cy);
                    cy = t;
                } else {
                    const slg_v t = S[k] & cy;
                    S[k] ^= cy;
                    cy = t;
                }
            }
        }
        if (A->mn) { /* minima < 2^DW ≤ 128: one byte per lane, plane k adds 2^k */
            uint32_t w[7][SLG_VW];
#pragma GCC unroll 7
            for (int k = 0; k < DW; k++) memcpy(w[k], &m[k], sizeof m[k]);
            uint8_t *o = A->mn + (size_t)a * A->stride;
            for (unsigned g = 0; g * 8 < A->nl; g++) {
                uint64_t v = 0;
                for (int k = 0; k < DW; k++) v += ham_spread8[SLG_BYTE(w[k], g)] << k;
                const uint32_t e = SLG_BYTE(A->empty, g);
                for (unsigned i = 0; i < 8 && g * 8 + i < A->nl; i++)
                    o[g * 8 + i] = (e >> i) & 1u ? (uint8_t)PCANBNN_MIN_EMPTY : (uint8_t)(v >> (8 * i));
            }
        }
    }
    /* sums < 2^SW ≤ 4096: the low 8 planes and the rest as two byte-per-lane halves */
    uint32_t w[12][SLG_VW];
#pragma GCC unroll 12
    for (int k = 0; k < SW; k++) memcpy(w[k], &S[k], sizeof S[k]);
    for (unsigned g = 0; g * 8 < A->nl; g++) {
        uint64_t lo = 0, hi = 0;
        for (int k = 0; k < SW && k < 8; k++) lo += ham_spread8[SLG_BYTE(w[k], g)] << k;
        for (int k = 8; k < SW; k++) hi += ham_spread8[SLG_BYTE(w[k], g)] << (k - 8);
        const uint32_t e = SLG_BYTE(A->empty, g);
        for (unsigned i = 0; i < 8 && g * 8 + i < A->nl; i++)
            A->sc[g * 8 + i] = (e >> i) & 1u ? PCANBNN_SCORE_EMPTY
                                             : (uint32_t)((lo >> (8 * i)) & 0xff) + ((uint32_t)((hi >> (8 * i)) & 0xff) << 8);
    }
}

#define SLG_INST(B)                                                                \
    static void slg_block_c##B(const slg_args_t *A) { slg_block(A, B, 1); }         \
    static void slg_block_x##B(const slg_args_t *A) { slg_block(A, B, 0); }
SLG_INST(1) SLG_INST(2) SLG_INST(3) SLG_INST(4) SLG_INST(5) SLG_INST(6) SLG_INST(7) SLG_INST(8)
SLG_INST(9) SLG_INST(10) SLG_INST(11) SLG_INST(12) SLG_INST(13) SLG_INST(14) SLG_INST(15) SLG_INST(16)
SLG_INST(17) SLG_INST(18) SLG_INST(19) SLG_INST(20) SLG_INST(21) SLG_INST(22) SLG_INST(23) SLG_INST(24)
SLG_INST(25) SLG_INST(26) SLG_INST(27) SLG_INST(28) SLG_INST(29) SLG_INST(30) SLG_INST(31) SLG_INST(32)
SLG_INST(33) SLG_INST(34) SLG_INST(35) SLG_INST(36) SLG_INST(37) SLG_INST(38) SLG_INST(39) SLG_INST(40)
SLG_INST(41) SLG_INST(42) SLG_INST(43) SLG_INST(44) SLG_INST(45) SLG_INST(46) SLG_INST(47) SLG_INST(48)
SLG_INST(49) SLG_INST(50) SLG_INST(51) SLG_INST(52) SLG_INST(53) SLG_INST(54) SLG_INST(55) SLG_INST(56)
SLG_INST(57) SLG_INST(58) SLG_INST(59) SLG_INST(60) SLG_INST(61) SLG_INST(62) SLG_INST(63) SLG_INST(64)

/* [bits][complement planes] */
#define SLG_PAIR(B) {slg_block_x##B, slg_block_c##B}
static void (*const slg_blocks[65][2])(const slg_args_t *) = {
    {NULL, NULL},
    SLG_PAIR(1), SLG_PAIR(2), SLG_PAIR(3), SLG_PAIR(4), SLG_PAIR(5), SLG_PAIR(6), SLG_PAIR(7), SLG_PAIR(8),
    SLG_PAIR(9), SLG_PAIR(10), SLG_PAIR(11), SLG_PAIR(12), SLG_PAIR(13), SLG_PAIR(14), SLG_PAIR(15), SLG_PAIR(16),
    SLG_PAIR(17), SLG_PAIR(18), SLG_PAIR(19), SLG_PAIR(20), SLG_PAIR(21), SLG_PAIR(22), SLG_PAIR(23), SLG_PAIR(24),
    SLG_PAIR(25), SLG_PAIR(26), SLG_PAIR(27), SLG_PAIR(28), SLG_PAIR(29), SLG_PAIR(30), SLG_PAIR(31), SLG_PAIR(32),
    SLG_PAIR(33), SLG_PAIR(34), SLG_PAIR(35), SLG_PAIR(36), SLG_PAIR(37), SLG_PAIR(38), SLG_PAIR(39), SLG_PAIR(40),
    SLG_PAIR(41), SLG_PAIR(42), SLG_PAIR(43), SLG_PAIR(44), SLG_PAIR(45), SLG_PAIR(46), SLG_PAIR(47), SLG_PAIR(48),
    SLG_PAIR(49), SLG_PAIR(50), SLG_PAIR(51), SLG_PAIR(52), SLG_PAIR(53), SLG_PAIR(54), SLG_PAIR(55), SLG_PAIR(56),
    SLG_PAIR(57), SLG_PAIR(58), SLG_PAIR(59), SLG_PAIR(60), SLG_PAIR(61), SLG_PAIR(62), SLG_PAIR(63), SLG_PAIR(64)};

void SLG_ENTRY(const host_hamming_t *h, uint32_t *scores, uint8_t *minima, const uint64_t *q64, size_t a_first,
               const uint32_t *q_off, size_t nq, unsigned r, int threads)
{
    const ham_slices_t *sl = &h->sl;
    void (*fn)(const slg_args_t *) = slg_blocks[h->bits][sl->npl == 2];
    /* the stored vectors may be wider than the registers (vw = 16 on every level, so that one layout serves all
     * of them and the map file): lane group g of a stored block is register vector g of each stored vector */
    const size_t sm = sl->vw / SLG_VW, SLANES = (size_t)32 * sl->vw;
    const size_t nb = sl->n_blocks * sm, n = h->n_images;
    const size_t nqg = (nq + HAM_QG - 1) / HAM_QG, ntask = nqg * nb;
    /* (query group, lane group) tasks: the lane group's planes serve HAM_QG queries from L1 */
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (size_t t = 0; t < ntask; t++) {
        const size_t b = t % nb, qg = t / nb, sb = b / sm, g = b % sm;
        const size_t i1 = (qg + 1) * HAM_QG < nq ? (qg + 1) * HAM_QG : nq;
        const size_t first = sb * SLANES + g * SLG_LANES; /* first image of the lane group */
        if (first >= n) continue;
        slg_args_t A;
        A.blk = (const slg_v *)sl->planes + (size_t)sl->slot_off[sb] * h->bits * sl->npl * sm + g;
        A.sm = sm;
        A.ns = sl->slot_off[sb + 1] - sl->slot_off[sb];
        A.empty = sl->empty + sb * sl->vw + g * SLG_VW;
        A.r = r;
        A.stride = n;
        A.nl = (unsigned)(first + SLG_LANES <= n ? SLG_LANES : n - first);
        for (size_t i = qg * HAM_QG; i < i1; i++) {
            A.na = q_off[i + 1] - q_off[i];
            A.q = q64 + (q_off[i] - a_first);
            A.sc = scores + i * n + first;
            A.mn = minima ? minima + (size_t)q_off[i] * n + first : NULL;
            fn(&A);
        }
    }
}
