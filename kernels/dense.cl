/* dense.cl — fully connected layer Y = act(X · Wᵀ + b), optional mean-pool over groups of P rows.
 *
 * Data layout (all fp32, all buffers prepared by src/cl/cl_dense.c):
 *   Wp    [np][K][NR]   W (N × K row-major) repacked at create into np = ceil(N / NR) column panels, each
 *                       contiguous along K: Wp[j][k][c] = W[j·NR + c][k], zero for columns ≥ N.
 *   bias  [Npad]        Npad = np · NR, zero-padded.
 *   X     [B][K]        the caller's rows, as given.
 *   Xp    [mt][K][MR]   X repacked per call by dense_pack_x into mt = ceil(B / MR) row tiles, contiguous along K:
 *                       Xp[t][k][r] = X[t·MR + r][k], zero for rows ≥ B.
 *   C     [mt·MR][Npad] act(X · Wᵀ + b), padded rows and columns (the host reads the B × N corner).
 *   Yp    [B/P][Npad]   mean of each group of P consecutive rows of C (dense_pool).
 *
 * Scheme (dense_gemm): one work-item per (column panel, block of row tiles), work-group size 1, so that PoCL's CPU
 * device turns each work-item into straight-line code on explicit float16 vectors (one AVX-512 register each).
 * The K loop is blocked by KC: the panel's KC × NR slice of Wp stays in L1 while every row tile of the block
 * streams its MR × KC slice of Xp (which stays in L2 across the block); MR × NR accumulators live in registers
 * (12 × 2 float16 = 24 of the 32 zmm registers by default) and are spilled to C between K blocks.
 * Summation order per output: bias, then k = 0 .. K-1 with fused multiply-add (the host twin does the same).
 */

#ifndef MR
#define MR 12 /* rows per register tile; 8..14 with NR = 32 (MR · NR/16 accumulators must fit the registers) */
#endif
#ifndef NR
#define NR 32 /* columns per register tile and per W panel; a multiple of 16 (float16 lanes): 32 or 64 */
#endif
#ifndef KC
#define KC 384 /* K block: KC · NR · 4 bytes of W panel kept hot (48 KiB at 384 × 32); 128..512 */
#endif

#if NR % 16 != 0
#error "NR must be a multiple of 16"
#endif
#define NV (NR / 16)

/* C tile rows (MR × NR, row stride Npad) += Xp tile · Wp panel over one K block, with bias at the first block and
 * the activation at the last. act: 0 none, 1 relu, 2 relu6. */
__kernel __attribute__((reqd_work_group_size(1, 1, 1)))
void dense_gemm(__global const float *restrict Xp, __global const float *restrict Wp,
                __global const float *restrict bias, __global float *restrict C, const int K, const int Npad,
                const int tiles_per_block, const int tiles_total, const int act)
{
    const int jp = get_global_id(0);
    const int t0 = get_global_id(1) * tiles_per_block;
    const int t1 = min(t0 + tiles_per_block, tiles_total);
    __global const float *wpanel = Wp + (size_t)jp * (size_t)K * NR;

    for (int k0 = 0; k0 < K; k0 += KC) {
        const int kn = min(KC, K - k0);
        const int last = k0 + KC >= K;
        __global const float16 *w = (__global const float16 *)(wpanel + (size_t)k0 * NR);
        for (int t = t0; t < t1; t++) {
            float16 acc[MR][NV];
            __global float *c = C + (size_t)t * MR * (size_t)Npad + (size_t)jp * NR;
            if (k0 == 0) {
#pragma unroll
                for (int v = 0; v < NV; v++) {
                    const float16 b = vload16(0, bias + (size_t)jp * NR + 16 * v);
#pragma unroll
                    for (int r = 0; r < MR; r++) acc[r][v] = b;
                }
            } else {
#pragma unroll
                for (int r = 0; r < MR; r++)
#pragma unroll
                    for (int v = 0; v < NV; v++) acc[r][v] = vload16(0, c + (size_t)r * Npad + 16 * v);
            }
            __global const float *x = Xp + ((size_t)t * K + k0) * MR;
            for (int k = 0; k < kn; k++) {
                float16 wv[NV];
#pragma unroll
                for (int v = 0; v < NV; v++) wv[v] = w[k * NV + v];
#pragma unroll
                for (int r = 0; r < MR; r++) {
                    const float16 xr = (float16)(x[k * MR + r]);
#pragma unroll
                    for (int v = 0; v < NV; v++) acc[r][v] = fma(xr, wv[v], acc[r][v]);
                }
            }
            if (last && act != 0) {
#pragma unroll
                for (int r = 0; r < MR; r++)
#pragma unroll
                    for (int v = 0; v < NV; v++) {
                        acc[r][v] = fmax(acc[r][v], (float16)0.0f);
                        if (act == 2) acc[r][v] = fmin(acc[r][v], (float16)6.0f);
                    }
            }
#pragma unroll
            for (int r = 0; r < MR; r++)
#pragma unroll
                for (int v = 0; v < NV; v++) vstore16(acc[r][v], 0, c + (size_t)r * Npad + 16 * v);
        }
    }
}

/* Xp[t][k][r] = X[t·MR + r][k] (0 for rows ≥ B). One work-item per (k, row tile): the writes are contiguous,
 * the MR reads are strided by K but each touches a cache line that its neighbours in k reuse. */
__kernel void dense_pack_x(__global const float *restrict X, __global float *restrict Xp, const int B, const int K)
{
    const int k = get_global_id(0);
    const int t = get_global_id(1);
    if (k >= K) return;
    __global float *o = Xp + ((size_t)t * K + k) * MR;
#pragma unroll
    for (int r = 0; r < MR; r++) {
        const int row = t * MR + r;
        o[r] = row < B ? X[(size_t)row * K + k] : 0.0f;
    }
}

/* Yp[g][n] = (1/P) Σ_p C[g·P + p][n], 16 columns per work-item (Npad is a multiple of 16). Same order as the
 * host twin: sequential sum over p, then one multiply. */
__kernel void dense_pool(__global const float *restrict C, __global float *restrict Yp, const int Npad, const int P,
                         const float inv_p)
{
    const int v = get_global_id(0);
    const int g = get_global_id(1);
    if (16 * v >= Npad) return;
    float16 s = (float16)0.0f;
    for (int p = 0; p < P; p++) s += vload16(v, C + ((size_t)g * P + p) * (size_t)Npad);
    vstore16(s * inv_p, v, Yp + (size_t)g * Npad);
}
