/* hamming.cl — ADC minima on a bit-sliced code database (docs/algorithms.md §3.3–3.5).
 *
 * For every (query i, image j):  score[i][j] = Σ_a min_g max(0, popcount(q_a XOR g) − r)   (eq. (2) with
 * full-ball place classes of radius r; min_g max(0, h_g − r) = max(0, min_g h_g − r), so the radius is applied
 * once per query code, after the minimum).
 *
 * Why bit-sliced: PoCL 3.1 compiles for skylake-avx512, which has no vector popcount, so a plain
 * popcount(q ^ g) kernel runs at ~7e9 pairs/s. Here the database is transposed so that one bit of a 32*VW-lane
 * vector belongs to one image: choosing each plane or its complement by the query's bit (COMPL), a carry-save
 * (Harley–Seal) counter, a borrow-chain comparator and a bit-select minimum are all AND/OR/XOR on wide vectors:
 * ~50 vpternlogd for 512 code pairs at 20 bits on AVX-512 (3.7e10 pairs/s on one core of the dev machine).
 *
 * Layout (built by src/cl/cl_hamming.c from the CSR database):
 *   images are grouped in blocks of LANES = 32*VW consecutive images; lane L of a block is bit (L % 32) of
 *   uint component (L / 32) of a VT (= uintVW) vector.
 *   slot_off[b] .. slot_off[b+1]   the slots of block b: slot k holds code k of each image of the block; an image
 *                                  with fewer codes repeats its first code (a duplicate never changes a minimum).
 *   planes[((slot_off[b] + k) * BITS + t) * NPL + n]  VT: bit t of slot k's code, one lane per image; n = 0 the bit,
 *                                  n = 1 its complement (only with COMPL = 1; NPL = 1 + COMPL).
 *   empty[b]                       VT: lanes of images with no codes (they get the sentinels below).
 *   q_codes[q_off[i] .. q_off[i+1])  ulong query codes of query i (at most QMAX), bits ≥ BITS zero.
 * Outputs: scores[i * n_images + j] (uint; SCORE_EMPTY for an empty image j), and when want_minima != 0
 *   minima[(q_off[i] + a) * n_images + j] (uchar; MIN_EMPTY for an empty image j).
 * NDRange: (number of blocks, ceil(nq / QPW)), work-groups of 1: each work-item runs QPW queries over one block,
 * whose planes (slots · BITS · NPL · 4·VW bytes, 54 KB for 21 slots of 20 bits at VW = 16) stay in L1/L2 meanwhile.
 */

#ifndef BITS
#define BITS 20 /* code length in bits, 1..64: set by the host from the database */
#endif
#ifndef VW
#define VW 16 /* uint components per vector, 4 / 8 / 16: 16 fills an AVX-512 register (512 images per block) */
#endif
#ifndef QPW
#define QPW 8 /* queries per work-item: 1 .. 64; more amortises the per-work-item cost, fewer spreads small batches */
#endif
#ifndef COMPL
#define COMPL 1 /* 1: the database stores each plane and its complement, and the query's bits choose which one is
                   loaded (no XOR: 20 fewer vector ops per slot at 20 bits, for twice the memory); 0: one plane and
                   an XOR with the query's bit masks */
#endif
#ifndef QMAX
#define QMAX 32 /* most codes per query (API limit); sets the width of the score counter */
#endif

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define VT CAT(uint, VW)
#define VSTORE CAT(vstore, VW)
#define LANES (32 * VW)
#define NPL (1 + COMPL)

/* DW: bits of a distance 0..BITS; SW: bits of a score 0..QMAX*BITS (QMAX ≤ 32 so 5 more bits suffice). */
#if BITS < 2
#define DW 1
#elif BITS < 4
#define DW 2
#elif BITS < 8
#define DW 3
#elif BITS < 16
#define DW 4
#elif BITS < 32
#define DW 5
#elif BITS < 64
#define DW 6
#else
#define DW 7
#endif
#define SW (DW + 5)

#define SCORE_EMPTY 0xffffffffu
#define MIN_EMPTY 255u

/* Three-input logic. With AVX-512 (PoCL on an AVX-512 CPU defines __AVX512F__) each is one vpternlogd:
 * LLVM 15 does not form a majority in one vpternlogd from plain AND/OR/XOR, which costs ~40% more instructions.
 * Elsewhere (GPUs, other CPUs) plain OpenCL. Immediates: f(A = 0xF0, B = 0xCC, C = 0xAA). */
#if defined(__AVX512F__) && VW == 16 && !defined(HAM_PORTABLE)
typedef int ham_vsi __attribute__((vector_size(64)));
#define AS_V(x) __builtin_astype((VT)(x), ham_vsi)
#define TERN(a, b, c, imm) \
    __builtin_astype(__builtin_ia32_pternlogd512_mask(AS_V(a), AS_V(b), AS_V(c), (imm), (ushort)0xffff), VT)
#define HAVE_TERN 1
#elif defined(__AVX512F__) && defined(__AVX512VL__) && VW == 8 && !defined(HAM_PORTABLE)
typedef int ham_vsi __attribute__((vector_size(32)));
#define AS_V(x) __builtin_astype((VT)(x), ham_vsi)
#define TERN(a, b, c, imm) \
    __builtin_astype(__builtin_ia32_pternlogd256_mask(AS_V(a), AS_V(b), AS_V(c), (imm), (uchar)0xff), VT)
#define HAVE_TERN 1
#endif
#ifdef HAVE_TERN
#define XOR3(a, b, c) TERN(a, b, c, 0x96)   /* a ^ b ^ c */
#define MAJ(a, b, c) TERN(a, b, c, 0xe8)    /* majority: the carry of a + b + c */
#define BORROW(a, b, c) TERN(a, b, c, 0x8e) /* majority(¬a, b, c): the borrow of a − b − c */
#define SEL(s, x, y) TERN(s, x, y, 0xca)    /* s ? x : y */
#else
#define XOR3(a, b, c) ((a) ^ (b) ^ (c))
#define MAJ(a, b, c) bitselect((a), (c), (a) ^ (b))
#define BORROW(a, b, c) bitselect((c), (b), (a) ^ (b))
#define SEL(s, x, y) bitselect((y), (x), (s))
#endif

/* d = popcount(g XOR q) for every lane: g is one slot's BITS (· NPL) planes; with COMPL, qm[t] = the index of plane
 * t or of its complement (bit t of q set); without, qm[t] = all-ones where bit t of q is set. */
#if COMPL
#define PLANE(g, qm, t) ((g)[(qm)[t]])
#else
#define PLANE(g, qm, t) ((g)[t] ^ (VT)((qm)[t]))
#endif

/* Harley–Seal over pairs of planes: level L keeps a counter bit c[L] (weight 2^L) and parks every other carry
 * arriving from level L−1 in pend[L]; every branch depends on unrolled loop constants only, and so does whether
 * c[L] is still zero (then a half adder suffices). */
static inline __attribute__((always_inline)) void count_bits(VT *c, global const VT *g, const uint *qm)
{
    VT pend[DW];
#pragma unroll
    for (int L = 0; L < DW; L++) {
        c[L] = (VT)(0);
        pend[L] = (VT)(0);
    }
#pragma unroll
    for (int p = 0; p < BITS / 2; p++) {
        VT a = PLANE(g, qm, 2 * p);
        VT b = PLANE(g, qm, 2 * p + 1);
        VT carry;
        if (p == 0) {
            carry = a & b;
            c[0] = a ^ b;
        } else {
            carry = MAJ(a, b, c[0]);
            c[0] = XOR3(a, b, c[0]);
        }
#pragma unroll
        for (int L = 1; L < DW; L++) {
            if (((p + 1) & ((1 << (L - 1)) - 1)) != 0) break; /* no carry reaches level L at this pair */
            if ((((p + 1) >> (L - 1)) & 1) != 0) {          /* first of two: park it */
                pend[L] = carry;
                break;
            }
            if (p + 1 == (1 << L)) { /* first combine at level L: c[L] is still zero */
                VT t = pend[L] & carry;
                c[L] = pend[L] ^ carry;
                carry = t;
            } else {
                VT t = MAJ(pend[L], carry, c[L]);
                c[L] = XOR3(pend[L], carry, c[L]);
                carry = t;
            }
        }
    }
    /* Leftovers: the last plane when BITS is odd, and the parked carries; rippled in from their level. */
#if BITS % 2
    {
        VT v = PLANE(g, qm, BITS - 1);
#pragma unroll
        for (int k = 0; k < DW; k++) {
            VT t = c[k] & v;
            c[k] ^= v;
            v = t;
        }
    }
#endif
#pragma unroll
    for (int L = 1; L < DW; L++) {
        if ((((BITS / 2) >> (L - 1)) & 1) != 0) {
            VT v = pend[L];
#pragma unroll
            for (int k = L; k < DW; k++) {
                VT t = c[k] & v;
                c[k] ^= v;
                v = t;
            }
        }
    }
}

/* Un-slice 16 lanes: lane (32 w + 16 half + l) of the number whose bit k is in words[k * VW + w], nb bits. */
static inline __attribute__((always_inline)) uint16 lanes16(const uint *words, int nb, int w, int hf)
{
    const uint16 sh = (uint16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15) + (uint16)(16 * hf);
    uint16 v = (uint16)(0);
    for (int k = 0; k < nb; k++) v |= (((uint16)(words[k * VW + w]) >> sh) & (uint16)(1)) << (uint16)(k);
    return v;
}

kernel void hamming_scores(global const VT *planes, global const uint *slot_off, global const VT *empty,
                           const uint n_images, global const ulong *q_codes, global const uint *q_off,
                           const uint nq, const uint radius, global uint *scores, global uchar *minima,
                           const uint want_minima)
{
    const uint b = get_global_id(0);
    const uint s0 = slot_off[b];
    const uint ns = slot_off[b + 1] - s0;
    global const VT *blk = planes + (size_t)s0 * BITS * NPL;
    const VT emp = empty[b];
    const uint j0 = b * LANES;
    const uint nlanes = min((uint)LANES, n_images - j0);
    uint rm[DW]; /* radius bits as masks (radius ≥ 2^DW clears everything) */
#pragma unroll
    for (int k = 0; k < DW; k++) rm[k] = ((radius >> k) & 1u) ? 0xffffffffu : 0u;
    const uint r_big = (radius >> DW) != 0;

    const uint i_end = min(nq, (uint)(get_global_id(1) + 1) * QPW);
    for (uint i = get_global_id(1) * QPW; i < i_end; i++) {
        const uint a0 = q_off[i];
        const uint na = q_off[i + 1] - a0;
        VT S[SW];
#pragma unroll
        for (int k = 0; k < SW; k++) S[k] = (VT)(0);

        for (uint a = 0; a < na; a++) {
            const ulong q = q_codes[a0 + a];
            uint qm[BITS];
#pragma unroll
            for (int t = 0; t < BITS; t++)
#if COMPL
                qm[t] = 2u * t + (uint)((q >> t) & 1ul);
#else
                qm[t] = ((q >> t) & 1ul) ? 0xffffffffu : 0u;
#endif
            VT m[DW];
#pragma unroll
            for (int k = 0; k < DW; k++) m[k] = (VT)(0xffffffffu); /* 2^DW − 1 ≥ BITS */
            for (uint s = 0; s < ns; s++) {
                VT d[DW];
                count_bits(d, blk + (size_t)s * BITS * NPL, qm);
                /* lt = (d < m): the borrow out of d − m */
                VT br = (VT)(0);
#pragma unroll
                for (int k = 0; k < DW; k++) br = BORROW(d[k], m[k], br);
#pragma unroll
                for (int k = 0; k < DW; k++) m[k] = SEL(br, d[k], m[k]);
            }
            /* m ← max(0, m − r) */
            if (r_big) {
#pragma unroll
                for (int k = 0; k < DW; k++) m[k] = (VT)(0);
            } else if (radius) {
                VT br = (VT)(0);
                VT diff[DW];
#pragma unroll
                for (int k = 0; k < DW; k++) {
                    VT rk = (VT)(rm[k]);
                    diff[k] = XOR3(m[k], rk, br);
                    br = BORROW(m[k], rk, br);
                }
#pragma unroll
                for (int k = 0; k < DW; k++) m[k] = diff[k] & ~br;
            }
            /* S += m */
            {
                VT cy = (VT)(0);
#pragma unroll
                for (int k = 0; k < SW; k++) {
                    if (k < DW) {
                        VT ncy = MAJ(S[k], m[k], cy);
                        S[k] = XOR3(S[k], m[k], cy);
                        cy = ncy;
                    } else {
                        VT ncy = S[k] & cy;
                        S[k] ^= cy;
                        cy = ncy;
                    }
                }
            }
            if (want_minima) {
                global uchar *mo = minima + (size_t)(a0 + a) * n_images + j0;
                uint words[(DW + 1) * VW];
#pragma unroll
                for (int k = 0; k < DW; k++) VSTORE(m[k], k, words);
                VSTORE(emp, DW, words);
                for (int w = 0; w < VW; w++) {
                    for (int h = 0; h < 2; h++) {
                        const uint l0 = (uint)(w * 32 + h * 16);
                        if (l0 >= nlanes) break;
                        uint16 v = lanes16(words, DW + 1, w, h);
                        uint16 e = (v >> (uint16)(DW)) & (uint16)(1);
                        v = select(v & (uint16)((1u << DW) - 1u), (uint16)(MIN_EMPTY), e != (uint16)(0));
                        uchar16 c = convert_uchar16(v);
                        if (l0 + 16 <= nlanes) {
                            vstore16(c, 0, mo + l0);
                        } else {
                            uchar tmp[16];
                            vstore16(c, 0, tmp);
                            for (uint l = l0; l < nlanes; l++) mo[l] = tmp[l - l0];
                        }
                    }
                }
            }
        }
        /* write the scores of this query; empty images get the sentinel */
        global uint *so = scores + (size_t)i * n_images + j0;
        uint words[(SW + 1) * VW];
#pragma unroll
        for (int k = 0; k < SW; k++) VSTORE(S[k], k, words);
        VSTORE(emp, SW, words);
        for (int w = 0; w < VW; w++) {
            for (int h = 0; h < 2; h++) {
                const uint l0 = (uint)(w * 32 + h * 16);
                if (l0 >= nlanes) break;
                uint16 v = lanes16(words, SW + 1, w, h);
                uint16 e = (v >> (uint16)(SW)) & (uint16)(1);
                v = select(v & (uint16)((1u << SW) - 1u), (uint16)(SCORE_EMPTY), e != (uint16)(0));
                if (l0 + 16 <= nlanes) {
                    vstore16(v, 0, so + l0);
                } else {
                    uint tmp[16];
                    vstore16(v, 0, tmp);
                    for (uint l = l0; l < nlanes; l++) so[l] = tmp[l - l0];
                }
            }
        }
    }
}
