/* vfc_linalg.h — the dense linear algebra of VFC (Eigen), as C functions. Matrices are row-major doubles.
 * No exception leaves these functions: Eigen/allocation failures map to a status with a detail line. */
#ifndef PCANBNN_VFC_LINALG_H
#define PCANBNN_VFC_LINALG_H

#include <stddef.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Solve A X = B for a symmetric n × n matrix A (borrowed, not modified) and n × m right-hand sides B, which are
 * overwritten with X. Cholesky (LLT) first; if A is not numerically positive definite, pivoted LDLᵀ; if that
 * reports a zero pivot, LU with partial pivoting. A non-finite solution → PCANBNN_ERR_BACKEND ("singular"),
 * B then left as it was. */
pcanbnn_status_t vla_solve_sym(const double *A, size_t n, double *B, size_t m);

/* The same with LU and partial pivoting only (for comparison and for non-symmetric systems). */
pcanbnn_status_t vla_solve_lu(const double *A, size_t n, double *B, size_t m);

/* The L largest eigenpairs of a symmetric positive semi-definite n × n matrix A (borrowed): S (L values,
 * descending) and Q (n × L, orthonormal columns). 1 ≤ L ≤ n. Small problems (or L close to n) use the full
 * self-adjoint eigensolver; large ones a randomized subspace iteration (fixed seed, so deterministic) followed
 * by a Rayleigh–Ritz step, which is accurate for the fast-decaying spectra of Gaussian kernel matrices. */
pcanbnn_status_t vla_eig_sym_top(const double *A, size_t n, size_t L, double *Q, double *S);

/* The same, always with the full eigensolver (reference for tests). */
pcanbnn_status_t vla_eig_sym_top_exact(const double *A, size_t n, size_t L, double *Q, double *S);

#ifdef __cplusplus
}
#endif

#endif
