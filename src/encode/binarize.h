/* binarize.h — training of the code rotations of ALGORITHMS.md §2.2 (internal). Every binariser reduces to a
 * matrix R applied to the first d' PCA coordinates, bit i = [ (z[:d'] · R)_i ≥ 0 ]:
 *   ITQ       d' = b, R b × b orthogonal, trained (Gong & Lazebnik)
 *   SRP       d' = d, R d × b with i.i.d. N(0, 1) entries
 *   PCA-RR    d' = b, R b × b Haar-random orthogonal
 *   PCA-sign  d' = b, R = I_b
 * Matrices are row-major doubles. */
#ifndef PCANBNN_BINARIZE_H
#define PCANBNN_BINARIZE_H

#include <stddef.h>
#include <stdint.h>

#include "encode/rng.h"
#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Iterations of ITQ (the number used by Gong & Lazebnik). */
#define ENC_ITQ_ITERS 50

/* A Haar-random b × b orthogonal matrix: Gram–Schmidt (two passes) of a Gaussian matrix's columns, which is
 * the QR factorisation with the sign fix diag(R) > 0. */
pcanbnn_status_t enc_random_orthogonal(enc_rng_t *rng, size_t b, double *Q);

/* ITQ on V (n × b, borrowed; the first b PCA coordinates of the training rows), `iters` iterations from the
 * random orthogonal start drawn from rng: B = sgn(V R); Bᵀ V = S Ω Ŝᵀ; R = Ŝ Sᵀ. R (b × b) receives the result.
 * loss (NULL allowed; 2·iters + 1 values) receives ‖B − V R‖²_F after each half-step: loss[0] with the start R
 * and its B, then for each iteration the value after the R update (odd index) and after the next B update
 * (even index). Every half-step is an exact minimiser, so the sequence is non-increasing. */
pcanbnn_status_t enc_itq(const double *V, size_t n, size_t b, int iters, enc_rng_t *rng, double *R, double *loss);

/* ‖B − V R‖²_F with B = sgn(V R) (n × b, b × b). */
double enc_itq_loss(const double *V, size_t n, size_t b, const double *R);

/* Rotation R (d' × b) and d' for binariser `kind` with PCA dims d and Z (n × d; needed for ITQ only). */
pcanbnn_status_t enc_binarizer_train(pcanbnn_binarizer_t kind, const double *Z, size_t n, size_t d, unsigned b,
                                     uint64_t seed, double *R, size_t *d_prime);

/* Rows of R a binariser needs (b or d), or 0 when b and d do not fit the binariser. */
size_t enc_binarizer_rows(pcanbnn_binarizer_t kind, size_t d, unsigned b);

#ifdef __cplusplus
}
#endif

#endif
