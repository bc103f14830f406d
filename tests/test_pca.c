/* test_pca.c — PCA and binariser oracles of docs/algorithms.md §2.4: reconstruction error = sum of discarded
 * eigenvalues (divisor n), WᵀW = I, diagonal projected covariance with non-increasing λ, sign convention, ITQ
 * (R orthogonal, loss non-increasing, b = 1 = PCA-sign up to sign), SRP collision probability = θ/π, bit
 * balance, determinism. */
#define _GNU_SOURCE
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "train/binarize_train.h"
#include "core/rng.h"
#include "linalg/pca.h"
#include "pcanbnn.h"

/* X = G · diag(scale) · Q + offset with G standard normal, scale_j = 3 · 0.8^j, Q a random rotation: a spectrum
 * with distinct, decaying eigenvalues in random directions. n × D floats, malloc'ed. */
static float *make_data(size_t n, size_t D, uint64_t seed)
{
    rng_xoshiro_t r;
    rng_xoshiro_seed(&r, seed, 99);
    double *Q = malloc(D * D * sizeof *Q);
    assert_int_equal(enc_random_orthogonal(&r, D, Q), PCANBNN_OK);
    float *X = malloc(n * D * sizeof *X);
    double *g = malloc(D * sizeof *g);
    for (size_t i = 0; i < n; i++) {
        for (size_t j = 0; j < D; j++) g[j] = rng_xoshiro_normal(&r) * 3.0 * pow(0.8, (double)j);
        for (size_t k = 0; k < D; k++) {
            double s = 0.5 + 0.01 * (double)k;
            for (size_t j = 0; j < D; j++) s += g[j] * Q[j * D + k];
            X[i * D + k] = (float)s;
        }
    }
    free(g);
    free(Q);
    return X;
}

typedef struct pca_out {
    double *mean, *W, *lam, *lam_all, total, *Z;
} pca_out_t;

static void run_pca(const float *X, size_t n, size_t D, size_t d, int l2, pca_out_t *o)
{
    size_t r = n < D ? n : D;
    o->mean = malloc(D * sizeof(double));
    o->W = malloc(D * d * sizeof(double));
    o->lam = malloc(d * sizeof(double));
    o->lam_all = malloc(r * sizeof(double));
    o->Z = malloc(n * d * sizeof(double));
    assert_int_equal(pca_train(X, n, D, d, l2, o->mean, o->W, o->lam, o->lam_all, &o->total, o->Z), PCANBNN_OK);
}

static void free_pca(pca_out_t *o)
{
    free(o->mean);
    free(o->W);
    free(o->lam);
    free(o->lam_all);
    free(o->Z);
}

/* The oracles of §2.4 items 1 and 2 on one data set. */
static void check_pca(const float *X, size_t n, size_t D, size_t d)
{
    pca_out_t o;
    run_pca(X, n, D, d, 0, &o);
    size_t r = n < D ? n : D;
    /* mean */
    for (size_t k = 0; k < D; k++) {
        double m = 0;
        for (size_t i = 0; i < n; i++) m += X[i * D + k];
        assert_true(fabs(m / (double)n - o.mean[k]) < 1e-9);
    }
    /* WᵀW = I */
    for (size_t a = 0; a < d; a++)
        for (size_t b = 0; b < d; b++) {
            double s = 0;
            for (size_t k = 0; k < D; k++) s += o.W[k * d + a] * o.W[k * d + b];
            if (fabs(s - (a == b)) > 1e-10) fail_msg("W^T W [%zu][%zu] = %.3e", a, b, s);
        }
    /* λ non-increasing, non-negative; lambda = lam_all[0..d) */
    for (size_t j = 0; j + 1 < r; j++) assert_true(o.lam_all[j] >= o.lam_all[j + 1]);
    assert_true(o.lam_all[r - 1] >= 0);
    /* kept eigenvalues equal the computed ones, except those at the rounding level of the largest (the Gram
     * path replaces their vectors by a completion and reports 0) */
    for (size_t j = 0; j < d && j < r; j++)
        assert_true(fabs(o.lam[j] - o.lam_all[j]) <= 1e-12 * o.lam_all[0] ||
                    (o.lam[j] == 0 && o.lam_all[j] <= 1e-12 * (double)n * o.lam_all[0]));
    /* projected covariance = diag(λ_1..λ_d): Z from pca_train equals (x − μ)ᵀ W and has that covariance */
    for (size_t a = 0; a < d; a++)
        for (size_t b = 0; b < d; b++) {
            double s = 0;
            for (size_t i = 0; i < n; i++) s += o.Z[i * d + a] * o.Z[i * d + b];
            s /= (double)n;
            double want = a == b ? o.lam[a] : 0.0;
            if (fabs(s - want) > 1e-9 * o.lam_all[0]) fail_msg("cov(Z)[%zu][%zu] = %.6e, want %.6e", a, b, s, want);
        }
    /* reconstruction error (divisor n) = sum of the discarded eigenvalues */
    double err = 0;
    double *xc = malloc(D * sizeof *xc), *z = malloc(d * sizeof *z);
    for (size_t i = 0; i < n; i++) {
        for (size_t k = 0; k < D; k++) xc[k] = X[i * D + k] - o.mean[k];
        for (size_t j = 0; j < d; j++) {
            double s = 0;
            for (size_t k = 0; k < D; k++) s += xc[k] * o.W[k * d + j];
            z[j] = s;
            assert_true(fabs(s - o.Z[i * d + j]) < 1e-9 * sqrt(o.lam_all[0]) + 1e-12);
        }
        for (size_t k = 0; k < D; k++) {
            double rec = 0;
            for (size_t j = 0; j < d; j++) rec += o.W[k * d + j] * z[j];
            err += (xc[k] - rec) * (xc[k] - rec);
        }
    }
    err /= (double)n;
    double discarded = 0, kept = 0;
    for (size_t j = d; j < r; j++) discarded += o.lam_all[j];
    for (size_t j = 0; j < d; j++) kept += o.lam[j];
    printf("  n = %zu, D = %zu, d = %zu: reconstruction %.12g, discarded eigenvalues %.12g, trace - kept %.12g\n", n,
           D, d, err, discarded, o.total - kept);
    assert_true(fabs(err - discarded) <= 1e-9 * o.total);
    assert_true(fabs(err - (o.total - kept)) <= 1e-9 * o.total);
    /* sign convention: the largest-|·| entry of each column is positive */
    for (size_t j = 0; j < d; j++) {
        size_t best = 0;
        for (size_t k = 1; k < D; k++)
            if (fabs(o.W[k * d + j]) > fabs(o.W[best * d + j])) best = k;
        assert_true(o.W[best * d + j] > 0);
    }
    free(xc);
    free(z);
    free_pca(&o);
}

static void test_pca_covariance_path(void **state)
{
    (void)state;
    float *X = make_data(400, 48, 1);
    check_pca(X, 400, 48, 12);
    check_pca(X, 400, 48, 48); /* everything kept: zero reconstruction error */
    free(X);
}

static void test_pca_gram_path(void **state)
{
    (void)state;
    float *X = make_data(60, 300, 2); /* n < D: Gram trick */
    check_pca(X, 60, 300, 20);
    check_pca(X, 60, 300, 59); /* the full rank of the centred data */
    free(X);
}

static void test_pca_paths_agree(void **state)
{
    (void)state;
    /* the same data through both methods: 80 rows in 80 dims (covariance) and, padded with zero columns to 120
     * dims, through the Gram path; eigenvalues and the non-zero part of the eigenvectors must agree */
    size_t n = 80, D = 80, D2 = 120, d = 10;
    float *X = make_data(n, D, 3);
    float *X2 = calloc(n * D2, sizeof *X2);
    for (size_t i = 0; i < n; i++) memcpy(X2 + i * D2, X + i * D, D * sizeof(float));
    pca_out_t a, b;
    run_pca(X, n, D, d, 0, &a);
    run_pca(X2, n, D2, d, 0, &b);
    for (size_t j = 0; j < d; j++) {
        assert_true(fabs(a.lam[j] - b.lam[j]) < 1e-9 * a.lam[0]);
        for (size_t k = 0; k < D; k++) assert_true(fabs(a.W[k * d + j] - b.W[k * d + j]) < 1e-7);
        for (size_t k = D; k < D2; k++) assert_true(fabs(b.W[k * d + j]) < 1e-9);
    }
    free_pca(&a);
    free_pca(&b);
    free(X);
    free(X2);
}

static void test_pca_rank_deficient_completion(void **state)
{
    (void)state;
    /* 10 rows span at most 9 centred directions: asking for 20 completes the basis with λ = 0 */
    size_t n = 10, D = 50, d = 20;
    float *X = make_data(n, D, 4);
    pca_out_t o;
    run_pca(X, n, D, d, 0, &o);
    for (size_t a = 0; a < d; a++)
        for (size_t b = 0; b < d; b++) {
            double s = 0;
            for (size_t k = 0; k < D; k++) s += o.W[k * d + a] * o.W[k * d + b];
            assert_true(fabs(s - (a == b)) < 1e-10);
        }
    for (size_t j = 0; j < 9; j++) assert_true(o.lam[j] > 0);
    for (size_t j = 9; j < d; j++) assert_true(o.lam[j] == 0.0);
    /* projections on the completed axes are zero */
    for (size_t i = 0; i < n; i++)
        for (size_t j = 9; j < d; j++) assert_true(fabs(o.Z[i * d + j]) < 1e-9);
    free_pca(&o);
    free(X);
}

static void test_pca_l2_before_and_errors(void **state)
{
    (void)state;
    size_t n = 50, D = 8, d = 3;
    float *X = make_data(n, D, 5);
    pca_out_t o;
    run_pca(X, n, D, d, 1, &o);
    for (size_t k = 0; k < D; k++) {
        double m = 0;
        for (size_t i = 0; i < n; i++) {
            double nr = 0;
            for (size_t q = 0; q < D; q++) nr += (double)X[i * D + q] * X[i * D + q];
            m += X[i * D + k] / sqrt(nr);
        }
        assert_true(fabs(m / (double)n - o.mean[k]) < 1e-12);
    }
    assert_true(o.total <= 1.0 + 1e-12); /* unit rows: total variance ≤ 1 */
    double mean[8], W[64], lam[8];
    assert_int_equal(pca_train(X, 1, D, d, 0, mean, W, lam, NULL, NULL, NULL), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(pca_train(X, n, D, 9, 0, mean, W, lam, NULL, NULL, NULL), PCANBNN_ERR_INVALID_ARGUMENT);
    X[7] = NAN;
    assert_int_equal(pca_train(X, n, D, d, 0, mean, W, lam, NULL, NULL, NULL), PCANBNN_ERR_INVALID_ARGUMENT);
    free_pca(&o);
    free(X);
}

static void test_svd_square(void **state)
{
    (void)state;
    rng_xoshiro_t r;
    rng_xoshiro_seed(&r, 7, 0);
    double A[36], U[36], S[6], V[36];
    for (int i = 0; i < 36; i++) A[i] = rng_xoshiro_normal(&r);
    assert_int_equal(pca_svd_square(A, 6, U, S, V), PCANBNN_OK);
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) {
            double s = 0;
            for (int k = 0; k < 6; k++) s += U[i * 6 + k] * S[k] * V[j * 6 + k];
            assert_true(fabs(s - A[i * 6 + j]) < 1e-12);
        }
    for (int k = 0; k + 1 < 6; k++) assert_true(S[k] >= S[k + 1]);
}

static void check_orthogonal(const double *R, size_t b, double tol)
{
    for (size_t i = 0; i < b; i++)
        for (size_t j = 0; j < b; j++) {
            double s = 0;
            for (size_t k = 0; k < b; k++) s += R[k * b + i] * R[k * b + j];
            if (fabs(s - (i == j)) > tol) fail_msg("R^T R [%zu][%zu] = %.3e", i, j, s);
        }
}

static void test_itq_oracles(void **state)
{
    (void)state;
    size_t n = 3000, D = 64, d = 32, b = 16;
    float *X = make_data(n, D, 6);
    pca_out_t o;
    run_pca(X, n, D, d, 0, &o);
    double *V = malloc(n * b * sizeof *V);
    for (size_t i = 0; i < n; i++) memcpy(V + i * b, o.Z + i * d, b * sizeof *V);
    rng_xoshiro_t r;
    rng_xoshiro_seed(&r, 42, 1);
    double R[16 * 16], loss[2 * ENC_ITQ_ITERS + 1];
    assert_int_equal(enc_itq(V, n, b, ENC_ITQ_ITERS, &r, R, loss), PCANBNN_OK);
    check_orthogonal(R, b, 1e-9);
    for (int k = 0; k < 2 * ENC_ITQ_ITERS; k++)
        if (loss[k + 1] > loss[k] * (1 + 1e-12)) fail_msg("ITQ loss rose at half-step %d: %.9g -> %.9g", k, loss[k], loss[k + 1]);
    printf("  ITQ loss %.6g -> %.6g over %d iterations\n", loss[0], loss[2 * ENC_ITQ_ITERS], ENC_ITQ_ITERS);
    assert_true(loss[2 * ENC_ITQ_ITERS] < loss[0]);
    assert_true(fabs(enc_itq_loss(V, n, b, R) - loss[2 * ENC_ITQ_ITERS]) <= 1e-9 * loss[0]);
    /* ITQ beats a random rotation and the identity (PCA-sign) on its own objective */
    double Q[16 * 16], I[16 * 16];
    rng_xoshiro_seed(&r, 43, 3);
    assert_int_equal(enc_random_orthogonal(&r, b, Q), PCANBNN_OK);
    check_orthogonal(Q, b, 1e-12);
    for (size_t i = 0; i < b * b; i++) I[i] = (i % (b + 1)) == 0;
    assert_true(enc_itq_loss(V, n, b, R) < enc_itq_loss(V, n, b, Q));
    assert_true(enc_itq_loss(V, n, b, R) < enc_itq_loss(V, n, b, I));

    /* b = 1: R = ±1, so the codes are PCA-sign's or their complement */
    double R1[1];
    size_t dp = 0;
    assert_int_equal(enc_binarizer_train(PCANBNN_BINARIZER_ITQ, o.Z, n, d, 1, 9, R1, &dp), PCANBNN_OK);
    assert_int_equal(dp, 1);
    assert_true(fabs(fabs(R1[0]) - 1.0) < 1e-12);
    size_t same = 0, opposite = 0;
    for (size_t i = 0; i < n; i++) {
        int pcasign = o.Z[i * d] >= 0, itq = o.Z[i * d] * R1[0] >= 0;
        same += pcasign == itq;
        opposite += pcasign != itq;
    }
    assert_true(same == n || opposite == n);
    free(V);
    free_pca(&o);
    free(X);
}

static double angle(const double *a, const double *b, size_t d)
{
    double ab = 0, aa = 0, bb = 0;
    for (size_t k = 0; k < d; k++) {
        ab += a[k] * b[k];
        aa += a[k] * a[k];
        bb += b[k] * b[k];
    }
    return acos(ab / sqrt(aa * bb));
}

static void test_srp_collision_probability(void **state)
{
    (void)state;
    /* Pr[a bit differs] = θ/π for sign random projections; 200k planes drawn as 3125 SRP matrices of 64 bits */
    const size_t d = 128, b = 64, reps = 3125;
    double z1[128], z2[128];
    rng_xoshiro_t r;
    rng_xoshiro_seed(&r, 11, 0);
    for (size_t k = 0; k < d; k++) {
        z1[k] = rng_xoshiro_normal(&r);
        z2[k] = 0.75 * z1[k] + 0.5 * rng_xoshiro_normal(&r);
    }
    double p = angle(z1, z2, d) / M_PI;
    double *R = malloc(d * b * sizeof *R);
    size_t diff = 0, m = 0;
    for (size_t s = 0; s < reps; s++) {
        size_t dp = 0;
        assert_int_equal(enc_binarizer_train(PCANBNN_BINARIZER_SRP, NULL, 0, d, (unsigned)b, 1000 + s, R, &dp),
                         PCANBNN_OK);
        assert_int_equal(dp, d);
        for (size_t j = 0; j < b; j++) {
            double p1 = 0, p2 = 0;
            for (size_t k = 0; k < d; k++) {
                p1 += z1[k] * R[k * b + j];
                p2 += z2[k] * R[k * b + j];
            }
            diff += (p1 >= 0) != (p2 >= 0);
            m++;
        }
    }
    double emp = (double)diff / (double)m, se = sqrt(p * (1 - p) / (double)m);
    printf("  SRP: theta/pi = %.4f, empirical %.4f over %zu planes (%.2f standard errors)\n", p, emp, m,
           fabs(emp - p) / se);
    assert_true(fabs(emp - p) <= 4 * se);
    free(R);
}

static void test_bit_balance_and_determinism(void **state)
{
    (void)state;
    /* Gaussian data: ITQ and PCA-RR bits are each 1 on 50 ± 5 % of the training rows */
    size_t n = 4000, D = 48, d = 32;
    unsigned b = 20;
    float *X = make_data(n, D, 8);
    pca_out_t o;
    run_pca(X, n, D, d, 0, &o);
    const pcanbnn_binarizer_t kinds[] = {PCANBNN_BINARIZER_ITQ, PCANBNN_BINARIZER_PCA_RR};
    for (int t = 0; t < 2; t++) {
        double R[32 * 20], R2[32 * 20];
        size_t dp = 0, dp2 = 0;
        assert_int_equal(enc_binarizer_train(kinds[t], o.Z, n, d, b, 5, R, &dp), PCANBNN_OK);
        assert_int_equal(dp, b);
        check_orthogonal(R, b, 1e-9);
        for (unsigned j = 0; j < b; j++) {
            size_t ones = 0;
            for (size_t i = 0; i < n; i++) {
                double s = 0;
                for (size_t k = 0; k < b; k++) s += o.Z[i * d + k] * R[k * b + j];
                ones += s >= 0;
            }
            double frac = (double)ones / (double)n;
            if (fabs(frac - 0.5) > 0.05) fail_msg("%s bit %u is 1 on %.3f of the rows", pcanbnn_binarizer_name(kinds[t]), j, frac);
        }
        /* same seed → identical rotation; another seed → a different one */
        assert_int_equal(enc_binarizer_train(kinds[t], o.Z, n, d, b, 5, R2, &dp2), PCANBNN_OK);
        assert_memory_equal(R, R2, b * b * sizeof(double));
        assert_int_equal(enc_binarizer_train(kinds[t], o.Z, n, d, b, 6, R2, &dp2), PCANBNN_OK);
        assert_true(memcmp(R, R2, b * b * sizeof(double)) != 0);
    }
    /* PCA-sign is the identity; bits > d is refused by all but SRP */
    double R[64 * 64];
    size_t dp = 0;
    assert_int_equal(enc_binarizer_train(PCANBNN_BINARIZER_PCA_SIGN, o.Z, n, d, 4, 0, R, &dp), PCANBNN_OK);
    for (int i = 0; i < 16; i++) assert_true(R[i] == (i % 5 == 0 ? 1.0 : 0.0));
    assert_int_equal(enc_binarizer_train(PCANBNN_BINARIZER_ITQ, o.Z, n, d, 33, 0, R, &dp),
                     PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(enc_binarizer_train(PCANBNN_BINARIZER_SRP, o.Z, n, d, 64, 0, R, &dp), PCANBNN_OK);
    assert_int_equal(dp, d);
    assert_int_equal(enc_binarizer_train(PCANBNN_BINARIZER_SRP, o.Z, n, d, 65, 0, R, &dp),
                     PCANBNN_ERR_INVALID_ARGUMENT);
    free_pca(&o);
    free(X);
}

static void test_binarizer_names(void **state)
{
    (void)state;
    pcanbnn_binarizer_t k;
    const char *names[] = {"itq", "srp", "pcarr", "pcasign"};
    for (int i = 0; i < 4; i++) {
        assert_int_equal(pcanbnn_binarizer_from_name(&k, names[i]), PCANBNN_OK);
        assert_int_equal((int)k, i);
        assert_string_equal(pcanbnn_binarizer_name(k), names[i]);
    }
    assert_int_equal(pcanbnn_binarizer_from_name(&k, "lsh"), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_null(pcanbnn_binarizer_name((pcanbnn_binarizer_t)7));
}

static void test_rng_golden(void **state)
{
    (void)state;
    /* the seeded streams behind every trained codec: a change here silently changes all codecs, so the first
     * values are pinned (integers exactly; normals to 1e-12, allowing libm's last-bit differences) */
    static const uint64_t want_u64[4] = {0xf4aa51180a7fdf56ull, 0xbe2e5718a3bab79bull, 0x20cce7783b783025ull,
                                         0xf5e1923178abc8ddull};
    static const double want_n[4] = {-0.013431445750121812, -0.30065291930077542, 1.9649860298577309,
                                     -0.49830005716940795};
    rng_xoshiro_t r;
    rng_xoshiro_seed(&r, 42, 2);
    for (int i = 0; i < 4; i++) assert_true(rng_xoshiro_u64(&r) == want_u64[i]);
    rng_xoshiro_seed(&r, 42, 2);
    for (int i = 0; i < 4; i++) assert_true(fabs(rng_xoshiro_normal(&r) - want_n[i]) < 1e-12);
    /* streams of one seed differ */
    rng_xoshiro_t a, b;
    rng_xoshiro_seed(&a, 42, 1);
    rng_xoshiro_seed(&b, 42, 2);
    assert_true(rng_xoshiro_u64(&a) != rng_xoshiro_u64(&b));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pca_covariance_path),
        cmocka_unit_test(test_pca_gram_path),
        cmocka_unit_test(test_pca_paths_agree),
        cmocka_unit_test(test_pca_rank_deficient_completion),
        cmocka_unit_test(test_pca_l2_before_and_errors),
        cmocka_unit_test(test_svd_square),
        cmocka_unit_test(test_itq_oracles),
        cmocka_unit_test(test_srp_collision_probability),
        cmocka_unit_test(test_bit_balance_and_determinism),
        cmocka_unit_test(test_binarizer_names),
        cmocka_unit_test(test_rng_golden),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
