/* pca.h — principal component analysis and small SVDs (Eigen), as C functions (docs/algorithms.md §2.3).
 * Matrices are row-major doubles unless stated. No exception leaves these functions: Eigen and allocation
 * failures map to a status with a detail line. */
#ifndef PCANBNN_PCA_H
#define PCANBNN_PCA_H

#include <stddef.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* PCA of the rows of X (n × D floats, borrowed), n ≥ 2, 1 ≤ d ≤ D.
 *  - l2_before: each row is first scaled to unit L2 norm (zero rows stay zero).
 *  - mean (D) receives μ; the covariance is Σ = (1/n) Σ_i (x_i − μ)(x_i − μ)ᵀ (divisor n).
 *  - W (D × d) receives the top-d eigenvectors of Σ as orthonormal columns, by decreasing eigenvalue, each with
 *    its largest-magnitude entry positive (the first such entry on ties); lambda (d) their eigenvalues.
 *    When d exceeds the rank of the centred data, the missing columns are a deterministic orthonormal
 *    completion (from the standard basis) with eigenvalue 0.
 *  - lambda_all (NULL allowed; min(n, D) values): every eigenvalue of Σ that the method computes, descending.
 *  - total_var (NULL allowed): trace Σ.
 *  - Z (NULL allowed; n × d): the projected training rows (x_i − μ)ᵀ W.
 * Method: eigen-decomposition of Σ (D × D) when n ≥ D, else of the Gram matrix (1/n) Xc Xcᵀ (n × n) with
 * W = Xcᵀ V Λ^(-1/2) / sqrt(n), re-orthonormalised. */
pcanbnn_status_t pca_train(const float *X, size_t n, size_t D, size_t d, int l2_before, double *mean, double *W,
                           double *lambda, double *lambda_all, double *total_var, double *Z);

/* SVD of a square b × b matrix A (borrowed): A = U diag(S) Vᵀ, S descending (b values), U and V b × b. */
pcanbnn_status_t pca_svd_square(const double *A, size_t b, double *U, double *S, double *V);

#ifdef __cplusplus
}
#endif

#endif
