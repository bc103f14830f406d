/* vfc_em.c — the EM of VFC (docs/algorithms.md §1.3–1.6): E-step, the three M-step solvers, and the reference's
 * two-stage schedule. Works on normalised coordinates; see vfc.h for the equations. */
#include "vfc/vfc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "linalg/vfc_linalg.h"

#define VFC_SIGMA2_MIN 1e-8 /* loop condition σ² > 1e-8 */

void vfc_kernel(const double *A, size_t n, const double *B, size_t m, size_t d, double beta, double *K)
{
    for (size_t i = 0; i < n; i++) {
        const double *a = A + i * d;
        for (size_t j = 0; j < m; j++) {
            const double *b = B + j * d;
            double s = 0;
            for (size_t k = 0; k < d; k++) {
                double t = a[k] - b[k];
                s += t * t;
            }
            K[i * m + j] = exp(-beta * s);
        }
    }
}

double vfc_estep(const double *Y, const double *V, size_t n, size_t d, double sigma2, double gamma, double a,
                 double *p)
{
    /* p_n = e^{−r/2σ²} / (e^{−r/2σ²} + (2πσ²)^{D/2} (1−γ)/(γa)) */
    const double t2 = pow(2.0 * 3.14159265358979323846 * sigma2, 0.5 * (double)d) * (1.0 - gamma) / (gamma * a);
    double e = 0, sp = 0;
    for (size_t i = 0; i < n; i++) {
        double r = 0;
        for (size_t k = 0; k < d; k++) {
            double t = Y[i * d + k] - V[i * d + k];
            r += t * t;
        }
        double t1 = exp(-r / (2.0 * sigma2));
        p[i] = t1 / (t1 + t2);
        e += p[i] * r;
        sp += p[i];
    }
    /* energy of the stopping test; the γ terms are dropped, as in the reference */
    return e / (2.0 * sigma2) + 0.5 * (double)d * sp * log(sigma2);
}

/* out (n × d) = A (n × m) · B (m × d) */
static void matmul(const double *A, const double *B, size_t n, size_t m, size_t d, double *out)
{
    for (size_t i = 0; i < n; i++) {
        double acc[VFC_MAX_DIM] = {0};
        const double *a = A + i * m;
        for (size_t j = 0; j < m; j++)
            for (size_t k = 0; k < d; k++) acc[k] += a[j] * B[j * d + k];
        for (size_t k = 0; k < d; k++) out[i * d + k] = acc[k];
    }
}

pcanbnn_status_t vfc_mstep_full(const double *K, const double *P, const double *Y, size_t n, size_t d,
                                double lambda, double sigma2, double *C, double *V)
{
    /* (K + λσ² diag(1/P)) C = Y; the matrix is symmetric positive definite, so Cholesky normally succeeds */
    double *A = malloc(n * n * sizeof *A);
    double *B = malloc(n * d * sizeof *B);
    if (!A || !B) {
        free(A);
        free(B);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "VFC: %zu×%zu kernel system", n, n);
    }
    memcpy(A, K, n * n * sizeof *A);
    for (size_t i = 0; i < n; i++) A[i * n + i] += lambda * sigma2 / P[i];
    memcpy(B, Y, n * d * sizeof *B);
    pcanbnn_status_t st = vla_solve_sym(A, n, B, d);
    free(A);
    if (st == PCANBNN_OK) {
        memcpy(C, B, n * d * sizeof *C);
        matmul(K, C, n, n, d, V);
    }
    free(B);
    return st;
}

pcanbnn_status_t vfc_mstep_sparse(const double *U, const double *Kt, const double *P, const double *Y, size_t n,
                                  size_t m, size_t d, double lambda, double sigma2, double *C, double *V)
{
    /* (Uᵀ P U + λσ² K̃) C = Uᵀ P Y */
    double *A = malloc(m * m * sizeof *A);
    double *B = calloc(m * d, sizeof *B);
    if (!A || !B) {
        free(A);
        free(B);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "SparseVFC: %zu control points", m);
    }
    for (size_t i = 0; i < m * m; i++) A[i] = lambda * sigma2 * Kt[i];
    for (size_t r = 0; r < n; r++) {
        const double *u = U + r * m;
        const double pr = P[r];
        for (size_t i = 0; i < m; i++) {
            double pu = pr * u[i];
            double *ai = A + i * m;
            for (size_t j = i; j < m; j++) ai[j] += pu * u[j];
            for (size_t k = 0; k < d; k++) B[i * d + k] += pu * Y[r * d + k];
        }
    }
    for (size_t i = 0; i < m; i++) /* K̃ is symmetric: mirror the upper triangle */
        for (size_t j = 0; j < i; j++) A[i * m + j] = A[j * m + i];
    pcanbnn_status_t st = vla_solve_sym(A, m, B, d);
    free(A);
    if (st == PCANBNN_OK) {
        memcpy(C, B, m * d * sizeof *C);
        matmul(U, C, n, m, d, V);
    }
    free(B);
    return st;
}

pcanbnn_status_t vfc_mstep_fast(const double *Q, const double *S, size_t L, const double *P, const double *Y,
                                size_t n, size_t d, double lambda, double sigma2, double *C, double *V)
{
    /* Woodbury on K ≈ Q S Qᵀ:  C = (1/λσ²) [P Y − P Q (λσ² S⁻¹ + Qᵀ P Q)⁻¹ Qᵀ P Y],  V = Q S Qᵀ C */
    const double ls = lambda * sigma2;
    double *T = calloc(L * L, sizeof *T);
    double *R = calloc(L * d, sizeof *R);
    if (!T || !R) {
        free(T);
        free(R);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "FastVFC: rank %zu", L);
    }
    for (size_t r = 0; r < n; r++) {
        const double *q = Q + r * L;
        for (size_t i = 0; i < L; i++) {
            double pq = P[r] * q[i];
            for (size_t j = i; j < L; j++) T[i * L + j] += pq * q[j];
            for (size_t k = 0; k < d; k++) R[i * d + k] += pq * Y[r * d + k];
        }
    }
    for (size_t i = 0; i < L; i++) {
        T[i * L + i] += ls / S[i];
        for (size_t j = 0; j < i; j++) T[i * L + j] = T[j * L + i];
    }
    pcanbnn_status_t st = vla_solve_sym(T, L, R, d); /* R ← Z = T⁻¹ Qᵀ P Y */
    free(T);
    if (st != PCANBNN_OK) {
        free(R);
        return st;
    }
    double *qc = calloc(L * d, sizeof *qc); /* Qᵀ C */
    if (!qc) {
        free(R);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "FastVFC: rank %zu", L);
    }
    for (size_t r = 0; r < n; r++) {
        const double *q = Q + r * L;
        for (size_t k = 0; k < d; k++) {
            double s = 0;
            for (size_t i = 0; i < L; i++) s += q[i] * R[i * d + k];
            C[r * d + k] = P[r] * (Y[r * d + k] - s) / ls;
        }
        for (size_t i = 0; i < L; i++)
            for (size_t k = 0; k < d; k++) qc[i * d + k] += q[i] * C[r * d + k];
    }
    for (size_t i = 0; i < L; i++)
        for (size_t k = 0; k < d; k++) qc[i * d + k] *= S[i];
    matmul(Q, qc, n, L, d, V);
    free(qc);
    free(R);
    return PCANBNN_OK;
}

/* Σ_n P_n r_n / (D Σ P_n) with r from the new V */
static double sigma2_update(const double *Y, const double *V, const double *P, size_t n, size_t d)
{
    double num = 0, sp = 0;
    for (size_t i = 0; i < n; i++) {
        double r = 0;
        for (size_t k = 0; k < d; k++) {
            double t = Y[i * d + k] - V[i * d + k];
            r += t * t;
        }
        num += P[i] * r;
        sp += P[i];
    }
    return num / ((double)d * sp);
}

static double dot(const double *a, const double *b, size_t len)
{
    double s = 0;
    for (size_t i = 0; i < len; i++) s += a[i] * b[i];
    return s;
}

/* tr(Cᵀ K̃ C) for the sparse field (m × d coefficients) */
static double quad_form(const double *Kt, const double *C, size_t m, size_t d)
{
    double s = 0;
    for (size_t i = 0; i < m; i++)
        for (size_t j = 0; j < m; j++) {
            double c = 0;
            for (size_t k = 0; k < d; k++) c += C[i * d + k] * C[j * d + k];
            s += Kt[i * m + j] * c;
        }
    return s;
}

typedef struct em_model {
    vfc_method_t method;
    size_t n, d, m;     /* m: coefficient rows (n for full/fast, M for sparse), or rank L for fast */
    const double *K;    /* full: n × n */
    const double *U;    /* sparse: n × M */
    const double *Kt;   /* sparse: M × M */
    const double *Q;    /* fast: n × L */
    const double *S;    /* fast: L */
} em_model_t;

/* One EM stage. C (rows × d) and V (n × d) are re-initialised to 0, σ² to Σ‖y‖²/(N D). */
static pcanbnn_status_t em_stage(const vfc_params_t *prm, const em_model_t *mdl, const double *Y, int update_gamma,
                                 double *gamma, double *p, double *C, double *V, double *sigma2_out,
                                 unsigned *iters)
{
    const size_t n = mdl->n, d = mdl->d;
    const size_t crow = mdl->method == VFC_SPARSE ? mdl->m : n;
    memset(C, 0, crow * d * sizeof *C);
    memset(V, 0, n * d * sizeof *V);
    double sigma2 = dot(Y, Y, n * d) / (double)(n * d);
    double E = 1, tecr = 1;
    int iter = 1; /* MATLAB's counter: at most max_iter − 1 iterations */
    unsigned ran = 0;
    if (!(sigma2 > VFC_SIGMA2_MIN)) {
        /* every displacement is already (numerically) zero: the zero field explains all matches; the reference
         * would not enter its loop and has no posteriors, so we define them as 1 [proposal] */
        for (size_t i = 0; i < n; i++) p[i] = 1.0;
    }
    while (iter < prm->max_iter && tecr > prm->ecr && sigma2 > VFC_SIGMA2_MIN) {
        /* E-step, and the energy with the previous C (before the M-step, as the reference) */
        double E_old = E;
        E = vfc_estep(Y, V, n, d, sigma2, *gamma, prm->a, p);
        double reg;
        if (mdl->method == VFC_SPARSE) reg = quad_form(mdl->Kt, C, mdl->m, d);
        else reg = dot(C, V, n * d); /* tr(Cᵀ K C) with V = K C (full) or Q S Qᵀ C (fast) */
        E += 0.5 * prm->lambda * reg;
        tecr = fabs((E - E_old) / E);
        /* M-step */
        for (size_t i = 0; i < n; i++)
            if (p[i] < prm->min_p) p[i] = prm->min_p;
        pcanbnn_status_t st;
        if (mdl->method == VFC_FULL)
            st = vfc_mstep_full(mdl->K, p, Y, n, d, prm->lambda, sigma2, C, V);
        else if (mdl->method == VFC_SPARSE)
            st = vfc_mstep_sparse(mdl->U, mdl->Kt, p, Y, n, mdl->m, d, prm->lambda, sigma2, C, V);
        else
            st = vfc_mstep_fast(mdl->Q, mdl->S, mdl->m, p, Y, n, d, prm->lambda, sigma2, C, V);
        if (st != PCANBNN_OK) return err_prefix(st, "VFC iteration %u", ran + 1);
        sigma2 = sigma2_update(Y, V, p, n, d);
        if (!isfinite(sigma2) || !isfinite(E))
            return err_set(PCANBNN_ERR_BACKEND, "VFC iteration %u: non-finite %s", ran + 1,
                           isfinite(E) ? "sigma2" : "energy");
        if (update_gamma) {
            double g;
            if (prm->gamma_soft) {
                double sp = 0;
                for (size_t i = 0; i < n; i++) sp += p[i];
                g = sp / (double)n;
            } else {
                size_t cnt = 0;
                for (size_t i = 0; i < n; i++) cnt += p[i] > prm->theta;
                g = (double)cnt / (double)n;
            }
            *gamma = g > 0.95 ? 0.95 : g < 0.05 ? 0.05 : g;
        }
        iter++;
        ran++;
    }
    *sigma2_out = sigma2;
    *iters = ran;
    return PCANBNN_OK;
}

void vfc_fit_free(vfc_fit_t *fit)
{
    if (!fit) return;
    free(fit->p);
    free(fit->v);
    fit->p = fit->v = NULL;
}

pcanbnn_status_t vfc_fit(const vfc_params_t *prm, const double *X, const double *Y, size_t n, size_t d,
                         const double *ctrl, size_t m, vfc_fit_t *fit)
{
    ARG_CHECK(prm && X && Y && fit, "vfc_fit: NULL argument");
    ARG_CHECK(n >= 1 && d >= 1 && d <= VFC_MAX_DIM, "vfc_fit: n = %zu, d = %zu", n, d);
    ARG_CHECK(!ctrl || m >= 1, "vfc_fit: explicit control points but m = 0");
    pcanbnn_status_t st = vfc_params_check(prm);
    if (st != PCANBNN_OK) return st;
    if (prm->method != VFC_SPARSE && n > VFC_MAX_DENSE)
        return err_set(PCANBNN_ERR_UNSUPPORTED,
                       "%s VFC on %zu matches needs two %zu×%zu matrices (%.1f GiB); at most %d matches, use the "
                       "sparse method",
                       prm->method == VFC_FULL ? "full" : "fast", n, n, n,
                       2.0 * (double)n * (double)n * 8.0 / 1073741824.0, VFC_MAX_DENSE);

    em_model_t mdl = {.method = prm->method, .n = n, .d = d};
    double *K = NULL, *U = NULL, *Kt = NULL, *Q = NULL, *S = NULL, *ctrl_buf = NULL;
    double *p = malloc(n * sizeof *p), *V = malloc(n * d * sizeof *V), *C = NULL;
    uint32_t *idx = NULL;
    if (!p || !V) goto oom;

    if (prm->method == VFC_SPARSE) {
        const double *cp = ctrl;
        size_t M = m;
        if (!cp) {
            size_t want = (size_t)prm->ctrl_points;
            idx = malloc(want * sizeof *idx);
            ctrl_buf = malloc(want * d * sizeof *ctrl_buf);
            if (!idx || !ctrl_buf) goto oom;
            M = vfc_choose_ctrl(X, n, d, want, prm->seed, idx);
            for (size_t j = 0; j < M; j++) memcpy(ctrl_buf + j * d, X + (size_t)idx[j] * d, d * sizeof *X);
            cp = ctrl_buf;
        }
        U = malloc(n * M * sizeof *U);
        Kt = malloc(M * M * sizeof *Kt);
        C = malloc(M * d * sizeof *C);
        if (!U || !Kt || !C) goto oom;
        vfc_kernel(X, n, cp, M, d, prm->beta, U);
        vfc_kernel(cp, M, cp, M, d, prm->beta, Kt);
        mdl.U = U;
        mdl.Kt = Kt;
        mdl.m = M;
    } else {
        K = malloc(n * n * sizeof *K);
        C = malloc(n * d * sizeof *C);
        if (!K || !C) goto oom;
        vfc_kernel(X, n, X, n, d, prm->beta, K);
        mdl.K = K;
        mdl.m = n;
        if (prm->method == VFC_FAST) {
            size_t L = prm->rank > 0 ? (size_t)prm->rank : (size_t)lround(sqrt((double)n));
            if (L < 1) L = 1;
            if (L > n) L = n;
            Q = malloc(n * L * sizeof *Q);
            S = malloc(L * sizeof *S);
            if (!Q || !S) goto oom;
            st = vla_eig_sym_top(K, n, L, Q, S);
            if (st != PCANBNN_OK) goto fail;
            /* drop numerically zero (or negative) eigenvalues: S⁻¹ must exist in the Woodbury form; the
             * columns of Q stay in place, only the leading `keep` are used */
            size_t keep = 0;
            while (keep < L && S[keep] > 1e-14 * S[0] && S[keep] > 0) keep++;
            if (keep < L) {
                for (size_t i = 0; i < n; i++) memmove(Q + i * keep, Q + i * L, keep * sizeof *Q);
                L = keep;
            }
            if (L == 0) {
                st = err_set(PCANBNN_ERR_BACKEND, "FastVFC: the kernel matrix has no positive eigenvalue");
                goto fail;
            }
            free(K); /* the low-rank model replaces K */
            K = NULL;
            mdl.K = NULL;
            mdl.Q = Q;
            mdl.S = S;
            mdl.m = L;
        }
    }

    double gamma = prm->gamma, sigma2 = 0;
    unsigned it[2] = {0, 0};
    int stages = prm->stages ? prm->stages : (prm->method == VFC_SPARSE ? 1 : 2);
    st = em_stage(prm, &mdl, Y, 1, &gamma, p, C, V, &sigma2, &it[0]);
    if (st == PCANBNN_OK && stages == 2) st = em_stage(prm, &mdl, Y, 0, &gamma, p, C, V, &sigma2, &it[1]);
    if (st != PCANBNN_OK) goto fail;

    fit->p = p;
    fit->v = V;
    fit->iters[0] = it[0];
    fit->iters[1] = it[1];
    fit->sigma2 = sigma2;
    fit->gamma = gamma;
    fit->n_ctrl = mdl.m;
    free(K), free(U), free(Kt), free(Q), free(S), free(C), free(ctrl_buf), free(idx);
    return PCANBNN_OK;
oom:
    st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "VFC: %zu matches (%s)", n,
                 prm->method == VFC_SPARSE ? "sparse" : prm->method == VFC_FULL ? "full" : "fast");
fail:
    free(K), free(U), free(Kt), free(Q), free(S), free(C), free(ctrl_buf), free(idx), free(p), free(V);
    return st;
}
