/* dense_avx2.c — the AVX2 level of the dense host twin: a 3 rows × 32 columns register tile with FMA, written
 * with intrinsics and named accumulators (12 ymm; GCC keeps an array of generic vectors on the stack here, which
 * made the generic tile of dense_tile.h run at ~4 GFLOP/s on an AVX2-only EPYC). Per k: 4 panel loads, 3
 * broadcasts, 12 FMAs — FMA-bound with 2 loads per cycle. Runs only when host_cpu_level() is avx2 (dense.c asks).
 *
 * Summation order per output: bias, then k = 0 .. K−1 fused, as the kernel and the other levels do. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "host/dense_impl.h"

#if defined(__x86_64__)
#include <immintrin.h>

/* The headers are in: from here on every function may use AVX2 + FMA (the avx2 level of host/cpu.h). */
#pragma GCC push_options
#pragma GCC target("avx2,fma,popcnt,bmi2")

#define NR HOST_DENSE_NR

#define ROW_FMA(R, X)                                                                                            \
    do {                                                                                                         \
        const __m256 xv = _mm256_broadcast_ss(X);                                                               \
        a##R##0 = _mm256_fmadd_ps(w0, xv, a##R##0);                                                              \
        a##R##1 = _mm256_fmadd_ps(w1, xv, a##R##1);                                                              \
        a##R##2 = _mm256_fmadd_ps(w2, xv, a##R##2);                                                              \
        a##R##3 = _mm256_fmadd_ps(w3, xv, a##R##3);                                                              \
    } while (0)

/* max(a, 0) then min(·, 6): _mm256_max_ps returns its second operand for NaN and for ±0, so NaN and −0 map to +0
 * as the kernel's fmax does (and as the generic tiles' lane-mask select does). */
#define ACT(A)                                                                                                   \
    do {                                                                                                         \
        A = _mm256_max_ps(A, zero);                                                                              \
        if (act == PCANBNN_ACT_RELU6) A = _mm256_min_ps(A, six);                                                 \
    } while (0)

/* Element (r, k) of the tile's X rows at xr + k·ks. */
static inline __attribute__((always_inline)) void tile3(float *c, size_t ldc, const float *x0, const float *x1,
                                                        const float *x2, size_t ks, const float *w, size_t kn,
                                                        const float *bias, int last, pcanbnn_activation_t act)
{
    __m256 a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23;
    if (bias) {
        a00 = a10 = a20 = _mm256_loadu_ps(bias);
        a01 = a11 = a21 = _mm256_loadu_ps(bias + 8);
        a02 = a12 = a22 = _mm256_loadu_ps(bias + 16);
        a03 = a13 = a23 = _mm256_loadu_ps(bias + 24);
    } else {
        a00 = _mm256_loadu_ps(c), a01 = _mm256_loadu_ps(c + 8);
        a02 = _mm256_loadu_ps(c + 16), a03 = _mm256_loadu_ps(c + 24);
        a10 = _mm256_loadu_ps(c + ldc), a11 = _mm256_loadu_ps(c + ldc + 8);
        a12 = _mm256_loadu_ps(c + ldc + 16), a13 = _mm256_loadu_ps(c + ldc + 24);
        a20 = _mm256_loadu_ps(c + 2 * ldc), a21 = _mm256_loadu_ps(c + 2 * ldc + 8);
        a22 = _mm256_loadu_ps(c + 2 * ldc + 16), a23 = _mm256_loadu_ps(c + 2 * ldc + 24);
    }
    for (size_t k = 0; k < kn; k++) {
        const float *wk = w + k * NR;
        const __m256 w0 = _mm256_load_ps(wk), w1 = _mm256_load_ps(wk + 8);
        const __m256 w2 = _mm256_load_ps(wk + 16), w3 = _mm256_load_ps(wk + 24);
        ROW_FMA(0, x0 + k * ks);
        ROW_FMA(1, x1 + k * ks);
        ROW_FMA(2, x2 + k * ks);
    }
    if (last && act != PCANBNN_ACT_NONE) {
        const __m256 zero = _mm256_setzero_ps(), six = _mm256_set1_ps(6.0f);
        ACT(a00);
        ACT(a01);
        ACT(a02);
        ACT(a03);
        ACT(a10);
        ACT(a11);
        ACT(a12);
        ACT(a13);
        ACT(a20);
        ACT(a21);
        ACT(a22);
        ACT(a23);
    }
    _mm256_storeu_ps(c, a00), _mm256_storeu_ps(c + 8, a01);
    _mm256_storeu_ps(c + 16, a02), _mm256_storeu_ps(c + 24, a03);
    _mm256_storeu_ps(c + ldc, a10), _mm256_storeu_ps(c + ldc + 8, a11);
    _mm256_storeu_ps(c + ldc + 16, a12), _mm256_storeu_ps(c + ldc + 24, a13);
    _mm256_storeu_ps(c + 2 * ldc, a20), _mm256_storeu_ps(c + 2 * ldc + 8, a21);
    _mm256_storeu_ps(c + 2 * ldc + 16, a22), _mm256_storeu_ps(c + 2 * ldc + 24, a23);
}

/* Packed X tile (3 consecutive floats per k). */
static void tile_packed(float *c, size_t ldc, const float *x, const float *w, size_t kn, const float *bias, int last,
                        pcanbnn_activation_t act)
{
    tile3(c, ldc, x, x + 1, x + 2, 3, w, kn, bias, last, act);
}

/* The caller's rows (rows past B repeat the last row: their outputs are padding). */
static void tile_rows(float *c, size_t ldc, const float *const *xr, const float *w, size_t kn, const float *bias,
                      int last, pcanbnn_activation_t act)
{
    tile3(c, ldc, xr[0], xr[1], xr[2], 1, w, kn, bias, last, act);
}

/* K blocks of HOST_DENSE_KC as on AVX-512 (192 and 128 measured 10 and 16 % slower on Zen 3 at 210 × 9216) */
const host_dense_kern_t host_dense_kern_avx2 = {3, HOST_DENSE_KC, tile_packed, tile_rows};

#pragma GCC pop_options
#endif
