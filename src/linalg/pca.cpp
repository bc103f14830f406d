/* pca.cpp — Eigen implementations behind pca.h. Every extern "C" body runs inside pca_guard(). */
#include "core/cxx_guard.hpp"
#include "linalg/pca.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <new>
#include <vector>

/* Eigen's own headers warn under -Wall -Wextra with AVX-512 (-march=native); not ours to fix */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-variable"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#pragma GCC diagnostic pop

#include "core/error.h"

namespace {

using MatR = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatC = Eigen::MatrixXd;

template <typename F> pcanbnn_status_t pca_guard(const char *what, F &&body)
{
    return cxx_guard("Eigen", what, std::forward<F>(body));
}

/* Orthonormalise column j of W against columns 0..j-1 (two passes of modified Gram–Schmidt, which is enough
 * for full double precision); returns the norm left before the final scaling. */
double orthonormalise_col(MatC &W, Eigen::Index j)
{
    double before = W.col(j).norm();
    for (int pass = 0; pass < 2; pass++)
        for (Eigen::Index k = 0; k < j; k++) W.col(j) -= W.col(k).dot(W.col(j)) * W.col(k);
    double nrm = W.col(j).norm();
    if (nrm > 0) W.col(j) /= nrm;
    return before > 0 ? nrm / before : 0.0;
}

/* The sign convention of docs/algorithms.md §2.3: the largest-|·| entry (first one on ties) is positive. */
void fix_sign(MatC &W, Eigen::Index j)
{
    Eigen::Index best = 0;
    double bv = -1;
    for (Eigen::Index i = 0; i < W.rows(); i++) {
        double a = std::fabs(W(i, j));
        if (a > bv) {
            bv = a;
            best = i;
        }
    }
    if (W(best, j) < 0) W.col(j) = -W.col(j);
}

} // namespace

extern "C" pcanbnn_status_t pca_train(const float *X, size_t n, size_t D, size_t d, int l2_before, double *mean,
                                      double *W_out, double *lambda, double *lambda_all, double *total_var,
                                      double *Z_out)
{
    ARG_CHECK(X && mean && W_out && lambda, "pca_train: NULL argument");
    ARG_CHECK(n >= 2, "pca_train: need at least 2 training rows, got %zu", n);
    ARG_CHECK(D >= 1 && d >= 1 && d <= D, "pca_train: need 1 <= d <= D, got d = %zu, D = %zu", d, D);
    return pca_guard("pca_train", [&]() -> pcanbnn_status_t {
        const Eigen::Index N = (Eigen::Index)n, DD = (Eigen::Index)D, dd = (Eigen::Index)d;
        MatR Xc = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(X, N, DD)
                      .cast<double>();
        if (!Xc.allFinite()) return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "pca_train: X has NaN or infinite values");
        if (l2_before)
            for (Eigen::Index i = 0; i < N; i++) {
                double nr = Xc.row(i).norm();
                if (nr > 0) Xc.row(i) /= nr;
            }
        Eigen::RowVectorXd mu = Xc.colwise().mean();
        Xc.rowwise() -= mu;
        const double trace = Xc.squaredNorm() / (double)n;

        const Eigen::Index r = std::min(N, DD); /* eigenvalues the chosen method yields */
        Eigen::VectorXd vals(r);                /* descending */
        MatC W(DD, dd);
        Eigen::Index have = 0; /* columns of W taken from eigenvectors with a usable eigenvalue */
        if (N >= DD) {
            MatC S = (Xc.transpose() * Xc) / (double)n;
            Eigen::SelfAdjointEigenSolver<MatC> es(S);
            if (es.info() != Eigen::Success)
                return err_set(PCANBNN_ERR_BACKEND, "pca_train: covariance eigensolver did not converge (D = %zu)", D);
            for (Eigen::Index j = 0; j < r; j++) vals(j) = es.eigenvalues()(DD - 1 - j);
            for (Eigen::Index j = 0; j < dd; j++) W.col(j) = es.eigenvectors().col(DD - 1 - j);
            have = dd;
        } else {
            /* Gram trick: Σ (Xcᵀ v) = λ (Xcᵀ v) for (1/n) Xc Xcᵀ v = λ v, and ‖Xcᵀ v‖² = n λ */
            MatC G = (Xc * Xc.transpose()) / (double)n;
            Eigen::SelfAdjointEigenSolver<MatC> es(G);
            if (es.info() != Eigen::Success)
                return err_set(PCANBNN_ERR_BACKEND, "pca_train: Gram eigensolver did not converge (n = %zu)", n);
            for (Eigen::Index j = 0; j < r; j++) vals(j) = es.eigenvalues()(N - 1 - j);
            /* eigenvalues at the rounding level of the largest one belong to the null space of the centred data
             * (its rank is at most n − 1); their vectors are noise and are completed below instead */
            const double tol = std::max(vals(0), 0.0) * 4.0 * DBL_EPSILON * (double)N;
            for (Eigen::Index j = 0; j < dd && j < r; j++) {
                if (!(vals(j) > tol)) break;
                W.col(j) = Xc.transpose() * es.eigenvectors().col(N - 1 - j);
                W.col(j) /= std::sqrt((double)n * vals(j));
                have = j + 1;
            }
            for (Eigen::Index j = 0; j < have; j++) orthonormalise_col(W, j);
        }
        for (Eigen::Index j = 0; j < r; j++)
            if (vals(j) < 0) vals(j) = 0; /* rounding below zero for a PSD matrix */
        /* deterministic orthonormal completion from the standard basis, eigenvalue 0 */
        Eigen::Index e = 0;
        for (Eigen::Index j = have; j < dd; j++) {
            for (;; e++) {
                if (e >= DD) return err_set(PCANBNN_ERR_INTERNAL, "pca_train: basis completion ran out of vectors");
                W.col(j).setZero();
                W(e, j) = 1.0;
                if (orthonormalise_col(W, j) > 1e-3) {
                    e++;
                    break;
                }
            }
        }
        for (Eigen::Index j = 0; j < dd; j++) fix_sign(W, j);

        for (Eigen::Index i = 0; i < DD; i++) mean[i] = mu(i);
        for (Eigen::Index i = 0; i < DD; i++)
            for (Eigen::Index j = 0; j < dd; j++) W_out[i * dd + j] = W(i, j);
        for (Eigen::Index j = 0; j < dd; j++) lambda[j] = j < have ? vals(j) : 0.0;
        if (lambda_all)
            for (Eigen::Index j = 0; j < r; j++) lambda_all[j] = vals(j);
        if (total_var) *total_var = trace;
        if (Z_out) {
            MatR Z = Xc * W;
            std::memcpy(Z_out, Z.data(), sizeof(double) * (size_t)N * d);
        }
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t pca_svd_square(const double *A, size_t b, double *U, double *S, double *V)
{
    ARG_CHECK(A && U && S && V && b >= 1, "pca_svd_square: NULL argument or b = 0");
    return pca_guard("pca_svd_square", [&]() -> pcanbnn_status_t {
        const Eigen::Index B = (Eigen::Index)b;
        MatC M = Eigen::Map<const MatR>(A, B, B);
        if (!M.allFinite()) return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "pca_svd_square: matrix is not finite");
        Eigen::JacobiSVD<MatC> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
        for (Eigen::Index i = 0; i < B; i++) {
            S[i] = svd.singularValues()(i);
            for (Eigen::Index j = 0; j < B; j++) {
                U[i * B + j] = svd.matrixU()(i, j);
                V[i * B + j] = svd.matrixV()(i, j);
            }
        }
        return PCANBNN_OK;
    });
}
