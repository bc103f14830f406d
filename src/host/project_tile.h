/* project_tile.h — the projector's loops written once with GCC vector extensions and instantiated per level
 * (project.c: portable; project_avx512.c under its target pragma; project_avx2.c takes only the codes loop).
 * Internal.
 *
 * Before including, define PT_VB (bytes per vector: 16 or 64) and PT_MR (rows per register tile) and PT_KERN
 * (the host_project_kern_t to define); or PT_CODES_ONLY and PT_CODES (the name of the codes function to define).
 *
 * Floating-point rule (see project.c): Z[i][c] = (…((0 + x_0·p_0) + x_1·p_1) + …) + x_{D−1}·p_{D−1}, every
 * product and every sum rounded to float (no fused multiply-add: the file must be compiled without FP
 * contraction, which -std=c11 implies in GCC and the attribute below pins), vectorised across the output columns
 * only; code bit b = [y_b ≥ 0] with y_b = fmaf(z_{d'−1}, R, …fmaf(z_0, R_0b, 0)…), exactly rounded on every
 * target. So every level gives the same floats and codes, bit for bit. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "host/project_impl.h"

#if defined(__GNUC__) && !defined(__clang__)
#define PT_NOFUSE __attribute__((optimize("fp-contract=off")))
#else
#define PT_NOFUSE
#endif

#ifndef PT_CODES_ONLY
#define PT_NR HOST_PROJ_NR
#define PT_W (PT_VB / 4)
#define PT_NV (PT_NR / PT_W)
typedef float pt_vf __attribute__((vector_size(PT_VB)));

PT_NOFUSE static void pt_tile(const float *Xc, size_t n, size_t D, size_t r0, const float *pp, float *Z, size_t d,
                              size_t c0)
{
    const float *xr[PT_MR];
    for (int r = 0; r < PT_MR; r++) xr[r] = Xc + (r0 + r < n ? r0 + r : n - 1) * D;
    pt_vf acc[PT_MR][PT_NV];
    for (int r = 0; r < PT_MR; r++)
        for (int v = 0; v < PT_NV; v++) acc[r][v] = (pt_vf){0};
    for (size_t k = 0; k < D; k++) {
        pt_vf b[PT_NV];
        for (int v = 0; v < PT_NV; v++) memcpy(&b[v], pp + k * PT_NR + PT_W * v, sizeof b[v]);
        for (int r = 0; r < PT_MR; r++) {
            const float a = xr[r][k];
            for (int v = 0; v < PT_NV; v++) {
                const pt_vf prod = a * b[v];
                acc[r][v] = acc[r][v] + prod;
            }
        }
    }
    for (int r = 0; r < PT_MR && r0 + r < n; r++) {
        float *zr = Z + (r0 + r) * d;
        float tmp[PT_NR];
        for (int v = 0; v < PT_NV; v++) memcpy(tmp + PT_W * v, &acc[r][v], sizeof acc[r][v]);
        size_t w = c0 + PT_NR <= d ? PT_NR : d - c0;
        memcpy(zr + c0, tmp, w * sizeof(float));
    }
}
#define PT_CODES pt_codes
static void pt_codes(const host_project_t *h, void *codes, const float *Z, size_t i0, size_t i1);
const host_project_kern_t PT_KERN = {PT_MR, pt_tile, pt_codes};
#endif

/* Codes of rows [i0, i1): fmaf is exactly rounded wherever it runs (an FMA instruction on AVX2, AVX-512 and
 * aarch64, where this loop vectorises across the bits; glibc's exact routine on the x86-64 baseline). */
static void PT_CODES(const host_project_t *h, void *codes, const float *Z, size_t i0, size_t i1)
{
    const size_t d = h->d, dp = h->dp;
    const unsigned bits = h->bits;
    for (size_t i = i0; i < i1; i++) {
        const float *z = Z + i * d;
        float y[64] = {0};
        for (size_t c = 0; c < dp; c++) {
            const float zc = z[c];
            const float *rr = h->R + c * bits;
            for (unsigned b = 0; b < bits; b++) y[b] = fmaf(zc, rr[b], y[b]);
        }
        uint64_t w = 0;
        for (unsigned b = 0; b < bits; b++)
            if (y[b] >= 0.0f) w |= UINT64_C(1) << b;
        if (bits <= 32) ((uint32_t *)codes)[i] = (uint32_t)w;
        else ((uint64_t *)codes)[i] = w;
    }
}
