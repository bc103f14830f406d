/* vfc_linalg.cpp — Eigen implementations behind vfc_linalg.h. Every extern "C" body runs inside vla_guard(). */
#include "core/cxx_guard.hpp"
#include "linalg/vfc_linalg.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <random>

/* Eigen's own headers warn under -Wall -Wextra with AVX-512 (-march=native); not ours to fix */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-variable"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#pragma GCC diagnostic pop

#include "core/error.h"

namespace {

using MatR = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapC = Eigen::Map<const MatR>;
using Map = Eigen::Map<MatR>;

template <typename F> pcanbnn_status_t vla_guard(const char *what, F &&body)
{
    return cxx_guard("Eigen", what, std::forward<F>(body));
}

bool all_finite(const MatR &x) { return x.allFinite(); }

/* Copy the top L eigenpairs of the (ascending) self-adjoint result into Q, S. */
void take_top(const Eigen::VectorXd &vals, const Eigen::MatrixXd &vecs, size_t n, size_t L, double *Q, double *S,
              const Eigen::MatrixXd *basis)
{
    const Eigen::Index k = vals.size();
    for (size_t j = 0; j < L; j++) {
        Eigen::Index c = k - 1 - (Eigen::Index)j;
        S[j] = vals(c);
        if (basis) {
            Eigen::VectorXd v = (*basis) * vecs.col(c);
            for (size_t i = 0; i < n; i++) Q[i * L + j] = v((Eigen::Index)i);
        } else {
            for (size_t i = 0; i < n; i++) Q[i * L + j] = vecs((Eigen::Index)i, c);
        }
    }
}

} // namespace

extern "C" pcanbnn_status_t vla_solve_sym(const double *A, size_t n, double *B, size_t m)
{
    ARG_CHECK(A && B && n > 0 && m > 0, "vla_solve_sym: empty or NULL system");
    return vla_guard("symmetric solve", [&]() -> pcanbnn_status_t {
        MapC a(A, (Eigen::Index)n, (Eigen::Index)n);
        Map b(B, (Eigen::Index)n, (Eigen::Index)m);
        MatR x;
        Eigen::LLT<Eigen::MatrixXd> llt(a);
        if (llt.info() == Eigen::Success) x = llt.solve(b);
        if (x.size() == 0 || !all_finite(x)) {
            Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
            if (ldlt.info() == Eigen::Success) x = ldlt.solve(b);
        }
        if (x.size() == 0 || !all_finite(x)) x = Eigen::PartialPivLU<Eigen::MatrixXd>(a).solve(b);
        if (!all_finite(x)) return err_set(PCANBNN_ERR_BACKEND, "symmetric solve: the %zu×%zu system is singular", n, n);
        b = x;
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t vla_solve_lu(const double *A, size_t n, double *B, size_t m)
{
    ARG_CHECK(A && B && n > 0 && m > 0, "vla_solve_lu: empty or NULL system");
    return vla_guard("LU solve", [&]() -> pcanbnn_status_t {
        MapC a(A, (Eigen::Index)n, (Eigen::Index)n);
        Map b(B, (Eigen::Index)n, (Eigen::Index)m);
        MatR x = Eigen::PartialPivLU<Eigen::MatrixXd>(a).solve(b);
        if (!all_finite(x)) return err_set(PCANBNN_ERR_BACKEND, "LU solve: the %zu×%zu system is singular", n, n);
        b = x;
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t vla_eig_sym_top_exact(const double *A, size_t n, size_t L, double *Q, double *S)
{
    ARG_CHECK(A && Q && S && n > 0 && L >= 1 && L <= n, "vla_eig_sym_top: need 1 <= L (%zu) <= n (%zu)", L, n);
    return vla_guard("eigendecomposition", [&]() -> pcanbnn_status_t {
        Eigen::MatrixXd a = MapC(A, (Eigen::Index)n, (Eigen::Index)n);
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(a);
        if (es.info() != Eigen::Success)
            return err_set(PCANBNN_ERR_BACKEND, "eigendecomposition of a %zu×%zu matrix did not converge", n, n);
        take_top(es.eigenvalues(), es.eigenvectors(), n, L, Q, S, nullptr);
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t vla_eig_sym_top(const double *A, size_t n, size_t L, double *Q, double *S)
{
    ARG_CHECK(A && Q && S && n > 0 && L >= 1 && L <= n, "vla_eig_sym_top: need 1 <= L (%zu) <= n (%zu)", L, n);
    /* subspace size: L plus oversampling; below ~500 rows, or when it is a large share of n, the full solver
     * costs about as much and is exact */
    size_t k = L + std::max<size_t>(10, L / 2);
    if (n <= 300 || 3 * k >= n) return vla_eig_sym_top_exact(A, n, L, Q, S);
    return vla_guard("eigendecomposition", [&]() -> pcanbnn_status_t {
        MapC a(A, (Eigen::Index)n, (Eigen::Index)n);
        std::mt19937_64 gen(0x5EEDull);
        std::normal_distribution<double> nd(0.0, 1.0);
        Eigen::MatrixXd omega((Eigen::Index)n, (Eigen::Index)k);
        for (Eigen::Index j = 0; j < omega.cols(); j++)
            for (Eigen::Index i = 0; i < omega.rows(); i++) omega(i, j) = nd(gen);
        /* randomized range finder with 2 power (subspace) iterations, re-orthonormalised each time; Gaussian
         * kernel spectra decay so fast that this already resolves the top L to ~1e-10 of the largest */
        Eigen::MatrixXd y = a * omega;
        Eigen::MatrixXd basis;
        for (int it = 0; it < 3; it++) {
            Eigen::HouseholderQR<Eigen::MatrixXd> qr(y);
            basis = qr.householderQ() * Eigen::MatrixXd::Identity((Eigen::Index)n, (Eigen::Index)k);
            if (it < 2) y = a * basis;
        }
        /* Rayleigh–Ritz on the subspace */
        Eigen::MatrixXd small = basis.transpose() * (a * basis);
        small = 0.5 * (small + small.transpose());
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(small);
        if (es.info() != Eigen::Success)
            return err_set(PCANBNN_ERR_BACKEND, "Rayleigh-Ritz eigensolver did not converge (%zu×%zu)", k, k);
        take_top(es.eigenvalues(), es.eigenvectors(), n, L, Q, S, &basis);
        return PCANBNN_OK;
    });
}
