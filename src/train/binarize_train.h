/* binarize_train.h — training of the binarisers' rotations (internal, full library; see encode/binarize.h). */
#ifndef PCANBNN_TRAIN_BINARIZE_TRAIN_H
#define PCANBNN_TRAIN_BINARIZE_TRAIN_H

#include <stddef.h>
#include <stdint.h>

#include "encode/binarize.h"
#include "core/rng.h"
#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A Haar-random b × b orthogonal matrix: Gram–Schmidt (two passes) of a Gaussian matrix's columns, which is
 * the QR factorisation with the sign fix diag(R) > 0. */
pcanbnn_status_t enc_random_orthogonal(rng_xoshiro_t *rng, size_t b, double *Q);

/* ITQ on V (n × b, borrowed; the first b PCA coordinates of the training rows), `iters` iterations from the
 * random orthogonal start drawn from rng: B = sgn(V R); Bᵀ V = S Ω Ŝᵀ; R = Ŝ Sᵀ. R (b × b) receives the result.
 * loss (NULL allowed; 2·iters + 1 values) receives ‖B − V R‖²_F after each half-step: loss[0] with the start R
 * and its B, then for each iteration the value after the R update (odd index) and after the next B update
 * (even index). Every half-step is an exact minimiser, so the sequence is non-increasing. */
pcanbnn_status_t enc_itq(const double *V, size_t n, size_t b, int iters, rng_xoshiro_t *rng, double *R, double *loss);

/* ‖B − V R‖²_F with B = sgn(V R) (n × b, b × b). */
double enc_itq_loss(const double *V, size_t n, size_t b, const double *R);

/* Rotation R (d' × b) and d' for binariser `kind` with PCA dims d and Z (n × d; needed for ITQ only). */
pcanbnn_status_t enc_binarizer_train(pcanbnn_binarizer_t kind, const double *Z, size_t n, size_t d, unsigned b,
                                     uint64_t seed, double *R, size_t *d_prime);

#ifdef __cplusplus
}
#endif

#endif
