/* vfc.h — Vector Field Consensus (internal interface of src/vfc/).
 *
 * Ma, Zhao, Tian, Yuille, Tu, "Robust Point Matching via Vector Field Consensus", IEEE TIP 2014, and the sparse
 * variant of Ma et al., Pattern Recognition 2013; equations and the reference schedule as restated in
 * docs/algorithms.md §1. Given N putative matches (x_n, x'_n), each point set is normalised on its own (mean 0, RMS
 * radius 1); the field v is learned on X = x̃, Y = x̃' − x̃ as a mixture of a Gaussian-noise inlier field in a
 * Gaussian-kernel RKHS (k = exp(−β‖x − x'‖²)) and a uniform outlier density 1/a, by EM:
 *   E-step  p_n = e^{−r_n/2σ²} / (e^{−r_n/2σ²} + (2πσ²)^{D/2} (1−γ)/(γa)),   r_n = ‖y_n − v_n‖²
 *   M-step  full:   (K + λσ² diag(1/P)) C = Y,                V = K C
 *           sparse: (Uᵀ P U + λσ² K̃) C = Uᵀ P Y,              V = U C       (M control points)
 *           fast:   Woodbury on K ≈ Q S Qᵀ (top L eigenpairs), V = Q S Qᵀ C
 *           σ² = Σ P_n r_n / (D Σ P_n),  γ = #{P_n > θ}/N clipped to [0.05, 0.95]
 * Inliers are {n : P_n > θ} of the final posteriors.
 *
 * Threading: all functions are reentrant; nothing is shared between calls. */
#ifndef PCANBNN_VFC_H
#define PCANBNN_VFC_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VFC_MAX_DIM 3
#define VFC_MIN_MATCHES 5     /* the C++ port's MIN_POINT_NUMBER */
#define VFC_MIN_SCALE 0.1     /* the C++ port's MIN_STANDARD_DEVIATION, in input units (pixels) */
#define VFC_MAX_DENSE 12000   /* full and fast VFC hold N×N doubles (1.1 GB each at this N); beyond, use sparse */

typedef enum vfc_method { VFC_SPARSE = 0, VFC_FULL = 1, VFC_FAST = 2 } vfc_method_t;

/* Parameters; vfc_params_default() gives the reference values (VFC_init.m, M = 16, method SparseVFC). */
typedef struct vfc_params {
    vfc_method_t method;
    int max_iter;      /* 500; at most max_iter − 1 iterations per stage (MATLAB's counter) */
    double gamma;      /* 0.9, initial inlier ratio */
    double beta;       /* 0.1, kernel width on normalised coordinates */
    double lambda;     /* 3, regularisation */
    double theta;      /* 0.75, inlier threshold on the posterior */
    double a;          /* 10, outlier density 1/a */
    double ecr;        /* 1e-5, energy change rate stop */
    double min_p;      /* 1e-5, floor on P in the M-step */
    int ctrl_points;   /* 16, M of SparseVFC */
    int rank;          /* L of FastVFC; 0 = round(sqrt(N)) */
    uint64_t seed;     /* control-point draw */
    int gamma_soft;    /* 0: γ = #{P > θ}/N (reference); 1: γ = ΣP/N (the paper's EM update) */
    int stages;        /* 0: reference schedule (full and fast 2, sparse 1); or 1 / 2 */
} vfc_params_t;

void vfc_params_default(vfc_params_t *p);
/* Check ranges; INVALID_ARGUMENT naming the field. */
pcanbnn_status_t vfc_params_check(const vfc_params_t *p);

/* ---- normalisation (reference norm2) ---- */
typedef struct vfc_norm {
    double mean[VFC_MAX_DIM];
    double scale; /* RMS radius sqrt(Σ‖x − mean‖²/N) */
} vfc_norm_t;

/* xn (n × d, caller-owned; may alias nothing) = (x − mean)/scale. Fills *nm even when the scale is too small;
 * returns 1 if scale < VFC_MIN_SCALE (degenerate: xn not written), 0 otherwise. */
int vfc_normalize(const double *x, size_t n, size_t d, double *xn, vfc_norm_t *nm);

/* ---- control points ---- */
/* Choose up to m rows of X (n × d) at random among its distinct rows (MATLAB: M random rows of unique(X)),
 * with a seeded generator; idx (m entries, caller-owned) receives their indices; returns how many were chosen
 * (min(m, number of distinct rows)). */
size_t vfc_choose_ctrl(const double *X, size_t n, size_t d, size_t m, uint64_t seed, uint32_t *idx);

/* ---- building blocks (exposed for the tests) ---- */
/* K (n × m, caller-owned) = exp(−β‖a_i − b_j‖²). */
void vfc_kernel(const double *A, size_t n, const double *B, size_t m, size_t d, double beta, double *K);
/* E-step: p (n) from Y, V (n × d), σ², γ, a; returns Σ p_n r_n /(2σ²) + (D/2)(Σ p_n) log σ². */
double vfc_estep(const double *Y, const double *V, size_t n, size_t d, double sigma2, double gamma, double a,
                 double *p);
/* One M-step solve for C (n × d or m × d) and V (n × d), given clamped posteriors P (n). */
pcanbnn_status_t vfc_mstep_full(const double *K, const double *P, const double *Y, size_t n, size_t d,
                                double lambda, double sigma2, double *C, double *V);
pcanbnn_status_t vfc_mstep_sparse(const double *U, const double *Kt, const double *P, const double *Y, size_t n,
                                  size_t m, size_t d, double lambda, double sigma2, double *C, double *V);
/* Q: n × L, S: L eigenvalues (all > 0). */
pcanbnn_status_t vfc_mstep_fast(const double *Q, const double *S, size_t L, const double *P, const double *Y,
                                size_t n, size_t d, double lambda, double sigma2, double *C, double *V);

/* ---- the EM on normalised data ---- */
typedef struct vfc_fit {
    double *p;           /* n posteriors of the last E-step, floored at min_p (the reference's final P) */
    double *v;           /* n × d fitted field at X, normalised units */
    unsigned iters[2];   /* iterations run in stage 1 and stage 2 (0 when one stage) */
    double sigma2, gamma;
    size_t n_ctrl;       /* control points used (sparse), rank used (fast), n (full) */
} vfc_fit_t;

/* Run EM on X, Y (n × d, normalised). ctrl: explicit control points (m × d, normalised) for SPARSE, or NULL to
 * draw them with p->seed. Allocates fit->p, fit->v (free with vfc_fit_free). n ≥ 1. */
pcanbnn_status_t vfc_fit(const vfc_params_t *p, const double *X, const double *Y, size_t n, size_t d,
                         const double *ctrl, size_t m, vfc_fit_t *fit);
void vfc_fit_free(vfc_fit_t *fit);

#ifdef __cplusplus
}
#endif

#endif
