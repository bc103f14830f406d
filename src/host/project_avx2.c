/* project_avx2.c — the AVX2 level of the projector host twin: a 3 rows × 32 columns tile with intrinsics and
 * named accumulators (GCC keeps an array of generic vectors on the stack at this width), a separate multiply and
 * add per term in the order of the rule in project_tile.h (so its floats equal every other level's), and the
 * codes loop of project_tile.h compiled with FMA. Runs only when host_cpu_level() is avx2 (project.c asks). */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "host/project_impl.h"

#if defined(__x86_64__)
#include <immintrin.h>

/* The headers are in: from here on every function may use AVX2 + FMA (the avx2 level of host/cpu.h). */
#pragma GCC push_options
#pragma GCC target("avx2,fma,popcnt,bmi2")

#define NR HOST_PROJ_NR

#define PT_CODES_ONLY
#define PT_CODES codes_avx2
#include "host/project_tile.h"

/* acc += x·w with the product rounded first: _mm256_mul_ps then _mm256_add_ps (never contracted: PT_NOFUSE) */
#define ROW(R, X)                                                                                                \
    do {                                                                                                         \
        const __m256 xv = _mm256_broadcast_ss(X);                                                               \
        a##R##0 = _mm256_add_ps(a##R##0, _mm256_mul_ps(xv, w0));                                                 \
        a##R##1 = _mm256_add_ps(a##R##1, _mm256_mul_ps(xv, w1));                                                 \
        a##R##2 = _mm256_add_ps(a##R##2, _mm256_mul_ps(xv, w2));                                                 \
        a##R##3 = _mm256_add_ps(a##R##3, _mm256_mul_ps(xv, w3));                                                 \
    } while (0)

#define STORE_ROW(R)                                                                                             \
    do {                                                                                                         \
        if (r0 + R < n) {                                                                                        \
            float tmp[NR];                                                                                       \
            _mm256_storeu_ps(tmp, a##R##0), _mm256_storeu_ps(tmp + 8, a##R##1);                                  \
            _mm256_storeu_ps(tmp + 16, a##R##2), _mm256_storeu_ps(tmp + 24, a##R##3);                            \
            memcpy(Z + (r0 + R) * d + c0, tmp, w * sizeof(float));                                               \
        }                                                                                                        \
    } while (0)

PT_NOFUSE static void tile3(const float *Xc, size_t n, size_t D, size_t r0, const float *pp, float *Z, size_t d,
                            size_t c0)
{
    const float *x0 = Xc + r0 * D;
    const float *x1 = Xc + (r0 + 1 < n ? r0 + 1 : n - 1) * D;
    const float *x2 = Xc + (r0 + 2 < n ? r0 + 2 : n - 1) * D;
    __m256 a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23;
    a00 = a01 = a02 = a03 = a10 = a11 = a12 = a13 = a20 = a21 = a22 = a23 = _mm256_setzero_ps();
    for (size_t k = 0; k < D; k++) {
        const float *pk = pp + k * NR;
        const __m256 w0 = _mm256_load_ps(pk), w1 = _mm256_load_ps(pk + 8);
        const __m256 w2 = _mm256_load_ps(pk + 16), w3 = _mm256_load_ps(pk + 24);
        ROW(0, x0 + k);
        ROW(1, x1 + k);
        ROW(2, x2 + k);
    }
    const size_t w = c0 + NR <= d ? NR : d - c0;
    STORE_ROW(0);
    STORE_ROW(1);
    STORE_ROW(2);
}

const host_project_kern_t host_project_kern_avx2 = {3, tile3, codes_avx2};

#pragma GCC pop_options
#endif
