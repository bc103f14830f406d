/* project.cl — linear projection Z = (X − μ) · P and binary codes sign(Z[:, :d'] · R) (docs/algorithms.md §2.2–2.3).
 *
 * Layout (prepared by src/cl/cl_project.c):
 *   Xc   n × D row-major floats: the rows already centred by the host while uploading, Xc = s_i · x_i − μ with
 *        s_i = 1/‖x_i‖ under L2-before (0 for a zero row) else 1 — centring first keeps the fp32 error relative
 *        to |x − μ| rather than |x|, and it costs nothing extra because the rows are copied anyway.
 *   Pp   the D × d matrix P packed in column panels of NR: Pp[j][k][c] = P[k][j·NR + c] (0 for columns ≥ d), so a
 *        work-item streams its panel contiguously along k.
 *   Z    n × d row-major.
 *   R    d' × bits row-major; codes: n words of `bits` bits, uint (bits ≤ 32) or ulong, bit b = (y_b ≥ 0).
 * project_gemm: NDRange (ceil(n / MR), panels), work-groups of 1; each work-item keeps MR × NR accumulators in
 *   registers and walks k = 0 .. D−1 in order with fma (the host twin sums in the same order).
 * project_l2: one work-item per row of Z, divides it by its L2 norm (zero rows stay zero).
 * project_codes: one work-item per row, y = Z[i, :d'] · R, packed LSB-first.
 */

#ifndef MR
#define MR 8 /* rows per work-item, 1 .. 16: MR · NR / VW accumulator vectors must fit the registers */
#endif
#ifndef NR
#define NR 32 /* columns per work-item and panel: a multiple of VW, at most 64 */
#endif
#ifndef VW
#define VW 16 /* lanes of the vector type the tile is written in: 4, 8 or 16 */
#endif
#ifndef CBITS
#define CBITS 20 /* code bits for project_codes (1 .. 64), set by the host */
#endif

#if VW == 16
typedef float16 floatv;
#define VSTORE vstore16
#elif VW == 8
typedef float8 floatv;
#define VSTORE vstore8
#elif VW == 4
typedef float4 floatv;
#define VSTORE vstore4
#else
#error "VW must be 4, 8 or 16"
#endif
#if NR % VW != 0
#error "NR must be a multiple of VW"
#endif
#define NV (NR / VW)

kernel void project_gemm(global const float *Xc, const uint n, const uint D, global const floatv *Pp,
                         global float *Z, const uint d)
{
    const uint r0 = get_global_id(0) * MR;
    const uint j = get_global_id(1);
    global const float *xr[MR];
#pragma unroll
    for (int r = 0; r < MR; r++) xr[r] = Xc + (size_t)min(r0 + r, n - 1) * D; /* tail rows repeat the last row */
    floatv acc[MR][NV];
#pragma unroll
    for (int r = 0; r < MR; r++)
#pragma unroll
        for (int v = 0; v < NV; v++) acc[r][v] = (floatv)(0.0f);
    global const floatv *pp = Pp + (size_t)j * D * NV;
    for (uint k = 0; k < D; k++) {
        floatv b[NV];
#pragma unroll
        for (int v = 0; v < NV; v++) b[v] = pp[(size_t)k * NV + v];
#pragma unroll
        for (int r = 0; r < MR; r++) {
            const floatv a = (floatv)(xr[r][k]);
#pragma unroll
            for (int v = 0; v < NV; v++) acc[r][v] = fma(a, b[v], acc[r][v]);
        }
    }
    const uint c0 = j * NR;
#pragma unroll
    for (int r = 0; r < MR; r++) {
        if (r0 + r >= n) break;
        global float *zr = Z + (size_t)(r0 + r) * d;
        if (c0 + NR <= d) {
#pragma unroll
            for (int v = 0; v < NV; v++) VSTORE(acc[r][v], 0, zr + c0 + VW * v);
        } else {
            float tmp[NR];
#pragma unroll
            for (int v = 0; v < NV; v++) VSTORE(acc[r][v], 0, tmp + VW * v);
            for (uint c = c0; c < d; c++) zr[c] = tmp[c - c0];
        }
    }
}

kernel void project_l2(global float *Z, const uint d)
{
    global float *z = Z + (size_t)get_global_id(0) * d;
    float s = 0.0f;
    for (uint c = 0; c < d; c++) s = fma(z[c], z[c], s);
    if (s > 0.0f) {
        const float inv = 1.0f / sqrt(s);
        for (uint c = 0; c < d; c++) z[c] *= inv;
    }
}

kernel void project_codes(global const float *Z, const uint d, global const float *R, const uint dp,
                          global void *codes)
{
    const uint i = get_global_id(0);
    global const float *z = Z + (size_t)i * d;
    float y[CBITS];
#pragma unroll
    for (int b = 0; b < CBITS; b++) y[b] = 0.0f;
    for (uint c = 0; c < dp; c++) {
        const float zc = z[c];
        global const float *rr = R + (size_t)c * CBITS;
#pragma unroll
        for (int b = 0; b < CBITS; b++) y[b] = fma(zc, rr[b], y[b]);
    }
    ulong w = 0;
#pragma unroll
    for (int b = 0; b < CBITS; b++)
        if (y[b] >= 0.0f) w |= 1ul << b;
#if CBITS <= 32
    ((global uint *)codes)[i] = (uint)w;
#else
    ((global ulong *)codes)[i] = w;
#endif
}
