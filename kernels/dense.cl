/* dense.cl — fully connected layer Y = act(X · Wᵀ + b), optional mean-pool over groups of P rows.
 *
 * Data layout (all fp32, all buffers prepared by src/cl/cl_dense.c):
 *   Wp    [np][K][NR]   W (N × K row-major) repacked at create into np = ceil(N / NR) column panels, each
 *                       contiguous along K: Wp[j][k][c] = W[j·NR + c][k], zero for columns ≥ N.
 *   bias  [Npad]        Npad = np · NR, zero-padded.
 *   X     [B][K]        the caller's rows, as given.
 *   Xp    [mt][K][MR]   X repacked per call by dense_pack_x into mt = ceil(B / MR) row tiles, contiguous along K:
 *                       Xp[t][k][r] = X[t·MR + r][k], zero for rows ≥ B (dense_gemm; dense_gemm_rows reads X).
 *   C     [mt·MR][Npad] act(X · Wᵀ + b), padded rows and columns (the host reads the B × N corner).
 *   Yp    [B/P][Npad]   mean of each group of P consecutive rows of C (dense_pool).
 *
 * Scheme (dense_gemm, dense_gemm_rows): one work-item per (group of column panels, block of row tiles),
 * work-group size 1, so that PoCL's CPU device turns each work-item into straight-line code on explicit vectors
 * of VW lanes. The K loop is blocked by KC; per K block the item visits its panels in turn: a panel's KC × NR
 * slice of Wp is reused from L1/L2 while every row tile of the block streams its MR × KC slice of X, which stays
 * in L2 across the tiles and the panels. MR × NR / VW accumulator vectors live in registers and are spilled to C
 * between K blocks. The knobs follow the device (src/cl/cl_tune.c, docs/benchmarks.md "Kernel knobs"): by rule
 * 12 × 32 in float16 on AVX-512 (24 of 32 zmm), 6 × 16 in float8 on AVX2 (12 of 16 ymm), or what `pcanbnn tune`
 * measured best.
 * This is a CPU scheme: on a GPU it runs correctly but slowly (no local-memory tiling, one lane per work-group).
 * Summation order per output: bias, then k = 0 .. K-1 with fused multiply-add (the host twin does the same).
 */

#ifndef MR
#define MR 12 /* rows per register tile: MR · NR / VW accumulator vectors must fit the registers */
#endif
#ifndef NR
#define NR 32 /* columns per register tile and per W panel; a multiple of VW */
#endif
#ifndef VW
#define VW 16 /* lanes of the vector type the tile is written in: 4, 8 or 16 */
#endif
#ifndef KC
#define KC 384 /* K block: KC · NR · 4 bytes of W panel kept hot (48 KiB at 384 × 32); 64..1024 */
#endif

#ifndef PACK_KC
#define PACK_KC 256 /* K elements per dense_pack_x work-item; any value ≥ 16 */
#endif
#ifndef POOL_NC
#define POOL_NC 256 /* columns per dense_pool work-item; a multiple of VW */
#endif

#if VW == 16
typedef float16 floatv;
#define VLOAD vload16
#define VSTORE vstore16
#elif VW == 8
typedef float8 floatv;
#define VLOAD vload8
#define VSTORE vstore8
#elif VW == 4
typedef float4 floatv;
#define VLOAD vload4
#define VSTORE vstore4
#else
#error "VW must be 4, 8 or 16"
#endif
#if NR % VW != 0
#error "NR must be a multiple of VW"
#endif
#if POOL_NC % VW != 0
#error "POOL_NC must be a multiple of VW"
#endif
#define NV (NR / VW)

/* Row tiles [t0, t1) against column panels [jp0, jp1), over all of K: C = act(bias + X · Wᵀ) on that block.
 * xsrc is Xp (packed = 1) or the caller's B × K rows (packed = 0); the two kernels below inline this with a
 * constant `packed`, so each gets only its own inner loop. */
static inline void gemm_block(__global const float *restrict xsrc, const int packed, const int B,
                              __global const float *restrict Wp, __global const float *restrict bias,
                              __global float *restrict C, const int K, const int Npad, const int jp0, const int jp1,
                              const int t0, const int t1, const int act)
{
    for (int k0 = 0; k0 < K; k0 += KC) {
        const int kn = min(KC, K - k0);
        const int last = k0 + KC >= K;
        /* The block's KC-slice of X stays in L2 across the item's panels; each panel's slice of W in L1 across
         * the row tiles. */
        for (int jp = jp0; jp < jp1; jp++) {
            __global const floatv *w = (__global const floatv *)(Wp + ((size_t)jp * K + k0) * NR);
            for (int t = t0; t < t1; t++) {
                floatv acc[MR][NV];
                __global float *c = C + (size_t)t * MR * (size_t)Npad + (size_t)jp * NR;
                if (k0 == 0) {
#pragma unroll
                    for (int v = 0; v < NV; v++) {
                        const floatv b = VLOAD(0, bias + (size_t)jp * NR + VW * v);
#pragma unroll
                        for (int r = 0; r < MR; r++) acc[r][v] = b;
                    }
                } else {
#pragma unroll
                    for (int r = 0; r < MR; r++)
#pragma unroll
                        for (int v = 0; v < NV; v++) acc[r][v] = VLOAD(0, c + (size_t)r * Npad + VW * v);
                }
                if (packed) {
                    /* Xp tile: MR consecutive floats per k, one stream. */
                    __global const float *x = xsrc + ((size_t)t * K + k0) * MR;
                    for (int k = 0; k < kn; k++) {
                        floatv wv[NV];
#pragma unroll
                        for (int v = 0; v < NV; v++) wv[v] = w[k * NV + v];
#pragma unroll
                        for (int r = 0; r < MR; r++) {
                            const floatv xr = (floatv)(x[k * MR + r]);
#pragma unroll
                            for (int v = 0; v < NV; v++) acc[r][v] = fma(xr, wv[v], acc[r][v]);
                        }
                    }
                } else {
                    /* The caller's rows: MR streams of stride K. Rows past B repeat row B-1 (their outputs are
                     * padding, never read), which keeps the loop free of branches. */
                    __global const float *x[MR];
#pragma unroll
                    for (int r = 0; r < MR; r++) x[r] = xsrc + (size_t)min(t * MR + r, B - 1) * K + k0;
                    for (int k = 0; k < kn; k++) {
                        floatv wv[NV];
#pragma unroll
                        for (int v = 0; v < NV; v++) wv[v] = w[k * NV + v];
#pragma unroll
                        for (int r = 0; r < MR; r++) {
                            const floatv xr = (floatv)(x[r][k]);
#pragma unroll
                            for (int v = 0; v < NV; v++) acc[r][v] = fma(xr, wv[v], acc[r][v]);
                        }
                    }
                }
                if (last && act != 0) {
#pragma unroll
                    for (int r = 0; r < MR; r++)
#pragma unroll
                        for (int v = 0; v < NV; v++) {
                            acc[r][v] = fmax(acc[r][v], (floatv)0.0f);
                            if (act == 2) acc[r][v] = fmin(acc[r][v], (floatv)6.0f);
                        }
                }
#pragma unroll
                for (int r = 0; r < MR; r++)
#pragma unroll
                    for (int v = 0; v < NV; v++) VSTORE(acc[r][v], 0, c + (size_t)r * Npad + VW * v);
            }
        }
    }
}

/* Work-item (g, ib): column panels [g · panels_per_item, +panels_per_item) ∩ [0, panels) × row tiles
 * [ib · tiles_per_block, +tiles_per_block) ∩ [0, tiles_total), X packed (Xp). act: 0 none, 1 relu, 2 relu6.
 * Used when many column panels reuse each row of X (the packing pays off). */
__kernel __attribute__((reqd_work_group_size(1, 1, 1)))
void dense_gemm(__global const float *restrict Xp, __global const float *restrict Wp,
                __global const float *restrict bias, __global float *restrict C, const int K, const int Npad,
                const int tiles_per_block, const int tiles_total, const int act, const int panels_per_item,
                const int panels)
{
    const int t0 = get_global_id(1) * tiles_per_block;
    const int jp0 = get_global_id(0) * panels_per_item;
    gemm_block(Xp, 1, 0, Wp, bias, C, K, Npad, jp0, min(jp0 + panels_per_item, panels), t0,
               min(t0 + tiles_per_block, tiles_total), act);
}

/* Same, reading the caller's X (B × K) directly: for few column panels (N ≲ 256), where packing X would cost
 * about as much as the product. */
__kernel __attribute__((reqd_work_group_size(1, 1, 1)))
void dense_gemm_rows(__global const float *restrict X, __global const float *restrict Wp,
                     __global const float *restrict bias, __global float *restrict C, const int K, const int Npad,
                     const int tiles_per_block, const int tiles_total, const int act, const int panels_per_item,
                     const int panels, const int B)
{
    const int t0 = get_global_id(1) * tiles_per_block;
    const int jp0 = get_global_id(0) * panels_per_item;
    gemm_block(X, 0, B, Wp, bias, C, K, Npad, jp0, min(jp0 + panels_per_item, panels), t0,
               min(t0 + tiles_per_block, tiles_total), act);
}

/* Xp[t][k][r] = X[t·MR + r][k] (0 for rows ≥ B). One work-item per (PACK_KC-long piece of K, row tile), work-group
 * size 1 like dense_gemm: PoCL compiles one work-group function per local size, so a size fixed here means one
 * compilation for every shape. Reads are contiguous along each row; the MR · PACK_KC output floats stay in L1. */
__kernel __attribute__((reqd_work_group_size(1, 1, 1)))
void dense_pack_x(__global const float *restrict X, __global float *restrict Xp, const int B, const int K)
{
    const int k0 = get_global_id(0) * PACK_KC;
    const int k1 = min(k0 + PACK_KC, K);
    const int t = get_global_id(1);
    __global float *o = Xp + (size_t)t * K * MR;
    for (int r = 0; r < MR; r++) {
        const int row = t * MR + r;
        if (row < B) {
            __global const float *x = X + (size_t)row * K;
            for (int k = k0; k < k1; k++) o[(size_t)k * MR + r] = x[k];
        } else {
            for (int k = k0; k < k1; k++) o[(size_t)k * MR + r] = 0.0f;
        }
    }
}

/* Yp[g][n] = (1/P) Σ_p C[g·P + p][n]. One work-item per (POOL_NC columns, group), work-group size 1 (see above).
 * Same order as the host twin: sequential sum over p, then one multiply. Npad is a multiple of VW. */
__kernel __attribute__((reqd_work_group_size(1, 1, 1)))
void dense_pool(__global const float *restrict C, __global float *restrict Yp, const int Npad, const int P,
                const float inv_p)
{
    const int v0 = get_global_id(0) * (POOL_NC / VW);
    const int v1 = min(v0 + POOL_NC / VW, Npad / VW);
    const int g = get_global_id(1);
    for (int v = v0; v < v1; v++) {
        floatv s = (floatv)0.0f;
        for (int p = 0; p < P; p++) s += VLOAD(v, C + ((size_t)g * P + p) * (size_t)Npad);
        VSTORE(s * inv_p, v, Yp + (size_t)g * Npad);
    }
}
