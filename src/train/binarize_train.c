/* binarize_train.c — training of ITQ, sign random projection, PCA + random rotation and PCA-sign (docs/algorithms.md
 * §2.2). Applying a trained rotation is the project kernel's job (core). */
#include "train/binarize_train.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "linalg/pca.h"

pcanbnn_status_t enc_random_orthogonal(rng_xoshiro_t *rng, size_t b, double *Q)
{
    ARG_CHECK(rng && Q && b >= 1, "enc_random_orthogonal: NULL argument or b = 0");
    /* columns are drawn one at a time and orthogonalised against the previous ones; a Gaussian column is
     * linearly dependent with probability 0, but redraw if rounding makes it look so */
    for (size_t j = 0; j < b; j++) {
        for (int tries = 0;; tries++) {
            if (tries == 100) return err_set(PCANBNN_ERR_INTERNAL, "enc_random_orthogonal: degenerate draws");
            double n0 = 0;
            for (size_t i = 0; i < b; i++) {
                Q[i * b + j] = rng_xoshiro_normal(rng);
                n0 += Q[i * b + j] * Q[i * b + j];
            }
            for (int pass = 0; pass < 2; pass++)
                for (size_t k = 0; k < j; k++) {
                    double dot = 0;
                    for (size_t i = 0; i < b; i++) dot += Q[i * b + k] * Q[i * b + j];
                    for (size_t i = 0; i < b; i++) Q[i * b + j] -= dot * Q[i * b + k];
                }
            double nr = 0;
            for (size_t i = 0; i < b; i++) nr += Q[i * b + j] * Q[i * b + j];
            if (nr > 1e-12 * n0 && nr > 0) {
                nr = sqrt(nr);
                for (size_t i = 0; i < b; i++) Q[i * b + j] /= nr;
                break;
            }
        }
    }
    return PCANBNN_OK;
}

/* P = V R (n × b) */
static void mul_vr(const double *V, size_t n, size_t b, const double *R, double *P)
{
    for (size_t i = 0; i < n; i++) {
        double *p = P + i * b;
        const double *v = V + i * b;
        for (size_t q = 0; q < b; q++) p[q] = 0;
        for (size_t k = 0; k < b; k++) {
            double vk = v[k];
            const double *r = R + k * b;
            for (size_t q = 0; q < b; q++) p[q] += vk * r[q];
        }
    }
}

/* ‖B − P‖²_F for P = V R and the B given as ±1 signs (sgn(x ≥ 0) = +1) */
static double loss_of(const double *P, const signed char *B, size_t n, size_t b)
{
    double s = 0;
    for (size_t i = 0; i < n * b; i++) {
        double e = (double)B[i] - P[i];
        s += e * e;
    }
    return s;
}

static void sign_of(const double *P, signed char *B, size_t n, size_t b)
{
    for (size_t i = 0; i < n * b; i++) B[i] = P[i] >= 0 ? 1 : -1;
}

double enc_itq_loss(const double *V, size_t n, size_t b, const double *R)
{
    double *P = malloc(n * b * sizeof *P);
    signed char *B = malloc(n * b);
    double s = NAN;
    if (P && B) {
        mul_vr(V, n, b, R, P);
        sign_of(P, B, n, b);
        s = loss_of(P, B, n, b);
    }
    free(P);
    free(B);
    return s;
}

pcanbnn_status_t enc_itq(const double *V, size_t n, size_t b, int iters, rng_xoshiro_t *rng, double *R, double *loss)
{
    ARG_CHECK(V && rng && R && n >= 1 && b >= 1 && iters >= 0, "enc_itq: bad arguments");
    double *P = malloc(n * b * sizeof *P);
    signed char *B = malloc(n * b);
    double *C = malloc(4 * b * b * sizeof *C);
    pcanbnn_status_t st = PCANBNN_OK;
    if (!P || !B || !C) {
        st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "enc_itq: out of memory (n = %zu, b = %zu)", n, b);
        goto done;
    }
    double *U = C + b * b, *S = C + 2 * b * b, *Vs = C + 3 * b * b;
    double *Rt = malloc(b * b * sizeof *Rt);
    if (!Rt) {
        st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "enc_itq: out of memory");
        goto done;
    }
    st = enc_random_orthogonal(rng, b, Rt);
    if (st) {
        free(Rt);
        goto done;
    }
    mul_vr(V, n, b, Rt, P);
    sign_of(P, B, n, b);
    if (loss) loss[0] = loss_of(P, B, n, b);
    for (int it = 0; it < iters; it++) {
        /* R step: maximise tr(Bᵀ V R) over orthogonal R. With Bᵀ V = S Ω Ŝᵀ the maximiser is R = Ŝ Sᵀ. */
        memset(C, 0, b * b * sizeof *C);
        for (size_t i = 0; i < n; i++)
            for (size_t p = 0; p < b; p++) {
                double bp = B[i * b + p];
                const double *v = V + i * b;
                for (size_t q = 0; q < b; q++) C[p * b + q] += bp * v[q];
            }
        st = pca_svd_square(C, b, U, S, Vs);
        if (st) {
            free(Rt);
            goto done;
        }
        for (size_t p = 0; p < b; p++)
            for (size_t q = 0; q < b; q++) {
                double s = 0;
                for (size_t k = 0; k < b; k++) s += Vs[p * b + k] * U[q * b + k];
                Rt[p * b + q] = s;
            }
        mul_vr(V, n, b, Rt, P);
        if (loss) loss[2 * it + 1] = loss_of(P, B, n, b);
        /* B step: for fixed R the minimiser is B = sgn(V R) */
        sign_of(P, B, n, b);
        if (loss) loss[2 * it + 2] = loss_of(P, B, n, b);
    }
    memcpy(R, Rt, b * b * sizeof *R);
    free(Rt);
done:
    free(P);
    free(B);
    free(C);
    return st;
}

/* streams of the user seed, one per use, so that e.g. PCA-RR and the ITQ start differ */
enum { STREAM_ITQ = 1, STREAM_SRP = 2, STREAM_RR = 3 };

pcanbnn_status_t enc_binarizer_train(pcanbnn_binarizer_t kind, const double *Z, size_t n, size_t d, unsigned b,
                                     uint64_t seed, double *R, size_t *d_prime)
{
    ARG_CHECK(R && d_prime, "enc_binarizer_train: NULL argument");
    ARG_CHECK(b >= 1 && b <= 64, "enc_binarizer_train: bits must be 1..64, got %u", b);
    size_t rows = enc_binarizer_rows(kind, d, b);
    ARG_CHECK(rows > 0, "enc_binarizer_train: binarizer '%s' needs bits <= PCA dims (got %u bits, %zu dims)",
              pcanbnn_binarizer_name(kind) ? pcanbnn_binarizer_name(kind) : "?", b, d);
    rng_xoshiro_t rng;
    switch (kind) {
    case PCANBNN_BINARIZER_ITQ: {
        ARG_CHECK(Z && n >= 1, "enc_binarizer_train: ITQ needs the projected training data");
        double *V = malloc(n * b * sizeof *V);
        if (!V) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "ITQ: out of memory");
        for (size_t i = 0; i < n; i++) memcpy(V + i * b, Z + i * d, b * sizeof *V);
        rng_xoshiro_seed(&rng, seed, STREAM_ITQ);
        pcanbnn_status_t st = enc_itq(V, n, b, ENC_ITQ_ITERS, &rng, R, NULL);
        free(V);
        if (st) return st;
        break;
    }
    case PCANBNN_BINARIZER_SRP:
        rng_xoshiro_seed(&rng, seed, STREAM_SRP);
        for (size_t i = 0; i < d * b; i++) R[i] = rng_xoshiro_normal(&rng);
        break;
    case PCANBNN_BINARIZER_PCA_RR: {
        rng_xoshiro_seed(&rng, seed, STREAM_RR);
        pcanbnn_status_t st = enc_random_orthogonal(&rng, b, R);
        if (st) return st;
        break;
    }
    case PCANBNN_BINARIZER_PCA_SIGN:
        for (size_t i = 0; i < b; i++)
            for (size_t j = 0; j < b; j++) R[i * b + j] = i == j ? 1.0 : 0.0;
        break;
    }
    *d_prime = rows;
    return PCANBNN_OK;
}
