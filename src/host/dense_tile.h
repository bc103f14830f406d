/* dense_tile.h — the dense layer's register tile, written once with GCC vector extensions and instantiated per
 * instruction-set level (dense.c: portable, dense_avx2.c, dense_avx512.c under their target pragmas). Internal.
 *
 * Before including, define DT_VB (bytes per vector: 16, 32, 64), DT_MR (rows per tile; MR × NR / (DT_VB / 4)
 * accumulators plus one panel row must fit the register file), DT_KC (the K block) and DT_KERN (the
 * host_dense_kern_t to define).
 *
 * Summation order per output: bias, then k = 0 .. K−1, the kernel's order. Where the target has FMA (AVX2,
 * AVX-512, aarch64) a·b + c is fused (twice the throughput, and the kernel's fma() rounding); the SSE2 baseline
 * rounds the product and the sum separately. The levels therefore agree to a few ulps, not bit for bit (the
 * tests' tolerance covers it). */
#include <stdint.h>
#include <string.h>

#include "host/dense_impl.h"

#define DT_NR HOST_DENSE_NR
#define DT_W (DT_VB / 4)       /* floats per vector */
#define DT_NV (DT_NR / DT_W)   /* vectors per tile row */

typedef float dt_vf __attribute__((vector_size(DT_VB)));
typedef int32_t dt_vi __attribute__((vector_size(DT_VB)));

/* -std=c11 turns floating-point contraction off in GCC; the tile wants a*b+c fused where the target has FMA */
#if defined(__GNUC__) && !defined(__clang__)
#define DT_FUSED __attribute__((optimize("fp-contract=fast")))
#else
#define DT_FUSED
#endif

/* Element (r, k) of x is xr[r][k · ks]. Inlined into the two variants below with a constant ks, so each gets its
 * own tight loop. */
DT_FUSED static inline __attribute__((always_inline)) void dt_tile(float *c, size_t ldc, const float *const *xr,
                                                                   size_t ks, const float *w, size_t kn,
                                                                   const float *bias, int last,
                                                                   pcanbnn_activation_t act)
{
    dt_vf acc[DT_MR][DT_NV];
    if (bias) {
        for (int v = 0; v < DT_NV; v++) {
            dt_vf b;
            memcpy(&b, bias + DT_W * v, sizeof b);
            for (int r = 0; r < DT_MR; r++) acc[r][v] = b;
        }
    } else {
        for (int r = 0; r < DT_MR; r++)
            for (int v = 0; v < DT_NV; v++) memcpy(&acc[r][v], c + r * ldc + DT_W * v, sizeof(dt_vf));
    }
    for (size_t k = 0; k < kn; k++) {
        dt_vf wv[DT_NV];
        for (int v = 0; v < DT_NV; v++) memcpy(&wv[v], w + k * DT_NR + DT_W * v, sizeof(dt_vf));
        for (int r = 0; r < DT_MR; r++) {
            const float xv = xr[r][k * ks];
            for (int v = 0; v < DT_NV; v++) acc[r][v] += wv[v] * xv;
        }
    }
    if (last && act != PCANBNN_ACT_NONE) {
        const dt_vf zero = {0};
        const dt_vf six = zero + 6.0f;
        for (int r = 0; r < DT_MR; r++)
            for (int v = 0; v < DT_NV; v++) {
                /* Select with lane masks (C has no vector ?:); NaN compares false, so it maps to 0 as the
                 * kernel's fmax does. */
                dt_vi a = (dt_vi)acc[r][v] & (acc[r][v] > zero);
                if (act == PCANBNN_ACT_RELU6) {
                    const dt_vi lt = (dt_vf)a < six;
                    a = (a & lt) | ((dt_vi)six & ~lt);
                }
                acc[r][v] = (dt_vf)a;
            }
    }
    for (int r = 0; r < DT_MR; r++)
        for (int v = 0; v < DT_NV; v++) memcpy(c + r * ldc + DT_W * v, &acc[r][v], sizeof(dt_vf));
}

/* Packed X tile (MR consecutive floats per k). */
DT_FUSED static void dt_tile_packed(float *c, size_t ldc, const float *x, const float *w, size_t kn,
                                    const float *bias, int last, pcanbnn_activation_t act)
{
    const float *xr[DT_MR];
    for (int r = 0; r < DT_MR; r++) xr[r] = x + r;
    dt_tile(c, ldc, xr, DT_MR, w, kn, bias, last, act);
}

/* The caller's rows, MR streams (rows past B repeat the last row: their outputs are padding). */
DT_FUSED static void dt_tile_rows(float *c, size_t ldc, const float *const *xr, const float *w, size_t kn,
                                  const float *bias, int last, pcanbnn_activation_t act)
{
    dt_tile(c, ldc, xr, 1, w, kn, bias, last, act);
}

const host_dense_kern_t DT_KERN = {DT_MR, DT_KC, dt_tile_packed, dt_tile_rows};
