/* kernels_dense.c — dense layer: OpenCL vs host vs OpenBLAS cblas_sgemm (2 threads), side by side in one run.
 *
 * Shapes: fc6 B ∈ {21, 210, 672} × 9216 → 4096 and the PCA projection 672 × 4096 → 128 (--quick: B ∈ {21, 210}
 * for fc6, and the PCA shape). Each side is its own result {"bench": "dense", "backend", "B", "K", "N",
 * "median_s", "runs", "gflops", "max_err"}; gflops counts 2·B·K·N. Our sides time the whole call (pack X, GEMM
 * with bias and ReLU, read back); OpenBLAS times the bare sgemm. max_err is the largest |Y − Y_openblas − b|
 * after ReLU on both, a sanity check that each side computed the product it was timed on. The sides take turns
 * run by run (after one warm-up call each), so that drifting load on a shared machine hits all three alike. */
#include <cblas.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "common.h"
#include "pcanbnn.h"

typedef struct dense_case {
    size_t B, K, N;
} dense_case_t;

typedef struct fwd_arg {
    pcanbnn_dense_t *dense;
    float *Y;
    const float *X, *W;
    size_t B, K, N;
    int failed;
} fwd_arg_t;

static void run_forward(void *p)
{
    fwd_arg_t *a = p;
    if (pcanbnn_dense_forward(a->dense, a->Y, a->X, a->B, 1) != PCANBNN_OK) a->failed = 1;
}

static void run_sgemm(void *p)
{
    fwd_arg_t *a = p;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, (int)a->B, (int)a->N, (int)a->K, 1.0f, a->X, (int)a->K,
                a->W, (int)a->K, 0.0f, a->Y, (int)a->N);
}

static void report(const char *backend, const dense_case_t *c, double t, int runs, double err)
{
    bench_result_begin("dense", backend);
    bench_kv_int("B", (long long)c->B);
    bench_kv_int("K", (long long)c->K);
    bench_kv_int("N", (long long)c->N);
    bench_kv_num("median_s", t);
    bench_kv_int("runs", runs);
    bench_kv_num("gflops", 2.0 * (double)c->B * (double)c->K * (double)c->N / t * 1e-9);
    if (err >= 0) bench_kv_num("max_err", err);
    bench_result_end();
}

#define BENCH_MAX_RUNS 64

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *t, int n)
{
    qsort(t, (size_t)n, sizeof *t, cmp_double);
    return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

/* Largest |relu(ref + b) − Y| over the B × N outputs. */
static double max_err(const float *Y, const float *ref, const float *bias, size_t B, size_t N)
{
    double e = 0;
    for (size_t r = 0; r < B; r++)
        for (size_t n = 0; n < N; n++) {
            double want = (double)ref[r * N + n] + bias[n];
            if (want < 0) want = 0;
            double d = fabs((double)Y[r * N + n] - want);
            if (!(d <= e)) e = d;
        }
    return e;
}

void bench_kernels_dense(const bench_opts_t *o)
{
    static const dense_case_t full[] = {{21, 9216, 4096}, {210, 9216, 4096}, {672, 9216, 4096}, {672, 4096, 128}};
    static const dense_case_t quick[] = {{21, 9216, 4096}, {210, 9216, 4096}, {672, 4096, 128}};
    const dense_case_t *cases = o->quick ? quick : full;
    const size_t n_cases = o->quick ? sizeof quick / sizeof quick[0] : sizeof full / sizeof full[0];

    openblas_set_num_threads(2);
    pcanbnn_context_t *ctx[2] = {NULL, NULL};
    const char *names[3] = {"opencl", "host", "openblas"};
    if (pcanbnn_context_create(&ctx[0], PCANBNN_BACKEND_OPENCL, NULL) != PCANBNN_OK) {
        fprintf(stderr, "bench dense: no OpenCL backend (%s); OpenCL side skipped\n", pcanbnn_last_error());
        ctx[0] = NULL;
    }
    if (pcanbnn_context_create(&ctx[1], PCANBNN_BACKEND_HOST, NULL) != PCANBNN_OK) {
        fprintf(stderr, "bench dense: no host context (%s)\n", pcanbnn_last_error());
        ctx[1] = NULL;
    }

    for (size_t ci = 0; ci < n_cases; ci++) {
        const dense_case_t *c = &cases[ci];
        float *X = malloc(c->B * c->K * sizeof(float));
        float *W = malloc(c->N * c->K * sizeof(float));
        float *bias = malloc(c->N * sizeof(float));
        float *ref = malloc(c->B * c->N * sizeof(float));
        float *Y = malloc(c->B * c->N * sizeof(float));
        float *Y2 = malloc(c->B * c->N * sizeof(float));
        if (!X || !W || !bias || !ref || !Y || !Y2) {
            fprintf(stderr, "bench dense: out of memory for %zu × %zu → %zu\n", c->B, c->K, c->N);
            free(X), free(W), free(bias), free(ref), free(Y), free(Y2);
            continue;
        }
        bench_fill_uniform(X, c->B * c->K, 1 + (unsigned)ci, -1.0f, 1.0f);
        bench_fill_uniform(W, c->N * c->K, 100 + (unsigned)ci, -0.05f, 0.05f);
        bench_fill_uniform(bias, c->N, 200 + (unsigned)ci, -0.5f, 0.5f);

        fwd_arg_t arg[3] = {{NULL, Y, X, W, c->B, c->K, c->N, 0}, {NULL, Y2, X, W, c->B, c->K, c->N, 0},
                            {NULL, ref, X, W, c->B, c->K, c->N, 0}};
        void (*fn[3])(void *) = {run_forward, run_forward, run_sgemm};
        int on[3] = {0, 0, 1};
        for (int s = 0; s < 2; s++) {
            if (!ctx[s]) continue;
            if (pcanbnn_dense_create(&arg[s].dense, ctx[s], W, bias, c->N, c->K, PCANBNN_ACT_RELU) != PCANBNN_OK)
                fprintf(stderr, "bench dense: %s create failed: %s\n", names[s], pcanbnn_last_error());
            else on[s] = 1;
        }
        double t[3][BENCH_MAX_RUNS];
        const int runs = o->runs < BENCH_MAX_RUNS ? o->runs : BENCH_MAX_RUNS;
        for (int r = -1; r < runs; r++) /* r = -1: warm-up */
            for (int s = 0; s < 3; s++) {
                if (!on[s]) continue;
                const double t0 = bench_now();
                fn[s](&arg[s]);
                if (r >= 0) t[s][r] = bench_now() - t0;
            }
        for (int s = 0; s < 3; s++) {
            if (!on[s]) continue;
            if (arg[s].failed) fprintf(stderr, "bench dense: %s forward failed: %s\n", names[s], pcanbnn_last_error());
            else report(names[s], c, median(t[s], runs), runs, s < 2 ? max_err(arg[s].Y, ref, bias, c->B, c->N) : -1);
            pcanbnn_dense_destroy(arg[s].dense);
        }
        free(X), free(W), free(bias), free(ref), free(Y), free(Y2);
    }
    pcanbnn_context_destroy(ctx[0]);
    pcanbnn_context_destroy(ctx[1]);
}
