/* project.c — host twin of kernels/project.cl (the scheme is described in project.h). */
#include "host/project.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"

#define MR HOST_PROJ_MR
#define NR HOST_PROJ_NR

typedef float v16f __attribute__((vector_size(64)));

/* -std=c11 turns floating-point contraction off in GCC; the tile wants a*b+c fused (the kernel's fma()). */
#if defined(__GNUC__) && !defined(__clang__)
#define FUSED __attribute__((optimize("fp-contract=fast")))
#else
#define FUSED
#endif

void host_project_pack(float *pp, const float *P, size_t D, size_t d, size_t nr, int threads)
{
    const size_t panels = (d + nr - 1) / nr;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t k = 0; k < D; k++)
        for (size_t j = 0; j < panels; j++)
            for (size_t c = 0; c < nr; c++) {
                size_t col = j * nr + c;
                pp[(j * D + k) * nr + c] = col < d ? P[k * d + col] : 0.0f;
            }
}

void host_project_center(float *out, const float *X, size_t n, size_t D, const float *mean, int l2_before,
                         int threads)
{
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t i = 0; i < n; i++) {
        const float *x = X + i * D;
        float *o = out + i * D;
        float s = 1.0f;
        if (l2_before) {
            /* 16 float partial sums (a strict-order double sum does not vectorise and costs ~40% of a PCA call),
             * added in double */
            float part[16] = {0};
            size_t k = 0;
            for (; k + 16 <= D; k += 16)
                for (int l = 0; l < 16; l++) part[l] += x[k + l] * x[k + l];
            double q = 0;
            for (; k < D; k++) q += (double)x[k] * x[k];
            for (int l = 0; l < 16; l++) q += part[l];
            s = q > 0 ? (float)(1.0 / sqrt(q)) : 0.0f;
        }
        for (size_t k = 0; k < D; k++) o[k] = s * x[k] - mean[k];
    }
}

void host_project_release(host_project_t *h)
{
    if (!h) return;
    free(h->mean);
    free(h->pp);
    free(h->R);
    free(h->scratch);
    if (h->D) pthread_mutex_destroy(&h->lock);
    memset(h, 0, sizeof *h);
}

pcanbnn_status_t host_project_init(host_project_t *h, const float *mean, const float *P, size_t D, size_t d,
                                   const float *R, size_t dp, unsigned bits, unsigned flags, int threads)
{
    memset(h, 0, sizeof *h);
    h->D = D;
    h->d = d;
    h->dp = dp;
    h->bits = bits;
    h->flags = flags;
    h->panels = (d + NR - 1) / NR;
    pthread_mutex_init(&h->lock, NULL);
    h->mean = calloc(D, sizeof *h->mean);
    size_t pbytes = (h->panels * D * NR * sizeof(float) + 63) / 64 * 64;
    h->pp = aligned_alloc(64, pbytes);
    if (bits) h->R = malloc(dp * bits * sizeof *h->R);
    if (!h->mean || !h->pp || (bits && !h->R)) {
        host_project_release(h);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "projector: out of memory for %zu × %zu", D, d);
    }
    if (mean) memcpy(h->mean, mean, D * sizeof *h->mean);
    host_project_pack(h->pp, P, D, d, NR, threads);
    if (bits) memcpy(h->R, R, dp * bits * sizeof *h->R);
    return PCANBNN_OK;
}

/* One register tile: rows r0 .. r0+MR−1 (clamped to n) of panel j. */
FUSED static void tile(const float *Xc, size_t n, size_t D, size_t r0, const float *pp, float *Z, size_t d,
                       size_t c0)
{
    const float *xr[MR];
    for (int r = 0; r < MR; r++) xr[r] = Xc + (r0 + r < n ? r0 + r : n - 1) * D;
    v16f acc0[MR], acc1[MR];
    for (int r = 0; r < MR; r++) {
        acc0[r] = (v16f){0};
        acc1[r] = (v16f){0};
    }
    for (size_t k = 0; k < D; k++) {
        const v16f b0 = *(const v16f *)(pp + k * NR);
        const v16f b1 = *(const v16f *)(pp + k * NR + 16);
        for (int r = 0; r < MR; r++) {
            const float a = xr[r][k];
            acc0[r] = a * b0 + acc0[r];
            acc1[r] = a * b1 + acc1[r];
        }
    }
    for (int r = 0; r < MR && r0 + r < n; r++) {
        float *zr = Z + (r0 + r) * d;
        float tmp[NR];
        memcpy(tmp, &acc0[r], sizeof acc0[r]);
        memcpy(tmp + 16, &acc1[r], sizeof acc1[r]);
        size_t w = c0 + NR <= d ? NR : d - c0;
        memcpy(zr + c0, tmp, w * sizeof(float));
    }
}

static void l2_rows(float *Z, size_t n, size_t d, int threads)
{
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t i = 0; i < n; i++) {
        float *z = Z + i * d;
        float s = 0.0f;
        for (size_t c = 0; c < d; c++) s = fmaf(z[c], z[c], s);
        if (s > 0.0f) {
            const float inv = 1.0f / sqrtf(s);
            for (size_t c = 0; c < d; c++) z[c] *= inv;
        }
    }
}

pcanbnn_status_t host_project_run(host_project_t *h, float *Z, const float *X, size_t n, int threads)
{
    /* centred rows: the object's scratch when free, else a buffer of our own (calls from several threads) */
    float *xc = NULL;
    int locked = pthread_mutex_trylock(&h->lock) == 0;
    if (locked) {
        if (h->scratch_n < n) {
            free(h->scratch);
            h->scratch = malloc(n * h->D * sizeof(float));
            h->scratch_n = h->scratch ? n : 0;
        }
        xc = h->scratch;
    }
    int own = !xc;
    if (own) xc = malloc(n * h->D * sizeof(float));
    if (!xc) {
        if (locked) pthread_mutex_unlock(&h->lock);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "projector: out of memory for %zu rows of %zu", n, h->D);
    }
    host_project_center(xc, X, n, h->D, h->mean, (h->flags & PCANBNN_PROJECT_L2_BEFORE) != 0, threads);
    const size_t tiles = (n + MR - 1) / MR, np = h->panels, D = h->D, d = h->d;
    const float *pp = h->pp;
    /* panel-major order: consecutive work shares one panel of P (D · NR floats) in cache */
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t t = 0; t < tiles * np; t++) {
        const size_t j = t / tiles, tl = t % tiles;
        tile(xc, n, D, tl * MR, pp + j * D * NR, Z, d, j * NR);
    }
    if (own) free(xc);
    if (locked) pthread_mutex_unlock(&h->lock);
    if (h->flags & PCANBNN_PROJECT_L2_AFTER) l2_rows(Z, n, d, threads);
    return PCANBNN_OK;
}

FUSED void host_project_codes(const host_project_t *h, void *codes, const float *Z, size_t n, int threads)
{
    const size_t d = h->d, dp = h->dp;
    const unsigned bits = h->bits;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t i = 0; i < n; i++) {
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
