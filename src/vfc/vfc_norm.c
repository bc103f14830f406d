/* vfc_norm.c — per-set normalisation (reference norm2, docs/algorithms.md §1.1): subtract the mean, divide by the
 * RMS radius, one isotropic scale per point set. */
#include <math.h>

#include "vfc/vfc.h"

int vfc_normalize(const double *x, size_t n, size_t d, double *xn, vfc_norm_t *nm)
{
    double mean[VFC_MAX_DIM] = {0};
    for (size_t i = 0; i < n; i++)
        for (size_t k = 0; k < d; k++) mean[k] += x[i * d + k];
    for (size_t k = 0; k < d; k++) mean[k] /= (double)n;
    double ss = 0;
    for (size_t i = 0; i < n; i++)
        for (size_t k = 0; k < d; k++) {
            double t = x[i * d + k] - mean[k];
            ss += t * t;
        }
    double scale = sqrt(ss / (double)n);
    for (size_t k = 0; k < VFC_MAX_DIM; k++) nm->mean[k] = k < d ? mean[k] : 0.0;
    nm->scale = scale;
    if (!(scale >= VFC_MIN_SCALE)) return 1;
    for (size_t i = 0; i < n; i++)
        for (size_t k = 0; k < d; k++) xn[i * d + k] = (x[i * d + k] - mean[k]) / scale;
    return 0;
}
