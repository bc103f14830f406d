/* vfc_ctrl.c — SparseVFC control points: M random rows among the distinct rows of X (as MATLAB's
 * `unique(X, 'rows')` + random pick), from a seeded generator so runs are reproducible. */
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "vfc/vfc.h"

typedef struct row_ref {
    const double *row;
    uint32_t idx;
    uint32_t d;
} row_ref_t;

static int row_cmp(const void *pa, const void *pb)
{
    const row_ref_t *a = pa, *b = pb;
    for (uint32_t k = 0; k < a->d; k++) {
        if (a->row[k] < b->row[k]) return -1;
        if (a->row[k] > b->row[k]) return 1;
    }
    return (a->idx > b->idx) - (a->idx < b->idx); /* ties: lowest index first, so the result is deterministic */
}

static int u32_cmp(const void *pa, const void *pb)
{
    uint32_t a = *(const uint32_t *)pa, b = *(const uint32_t *)pb;
    return (a > b) - (a < b);
}

size_t vfc_choose_ctrl(const double *X, size_t n, size_t d, size_t m, uint64_t seed, uint32_t *idx)
{
    if (n == 0 || m == 0) return 0;
    row_ref_t *r = malloc(n * sizeof *r);
    uint32_t *uniq = malloc(n * sizeof *uniq);
    if (!r || !uniq) {
        /* out of memory for the de-duplication: take the first min(m, n) rows (possibly with repeats; the
         * M-step solver falls back to pivoted factorisations when K̃ is singular) */
        free(r);
        free(uniq);
        size_t k = m < n ? m : n;
        for (size_t i = 0; i < k; i++) idx[i] = (uint32_t)i;
        return k;
    }
    for (size_t i = 0; i < n; i++) r[i] = (row_ref_t){X + i * d, (uint32_t)i, (uint32_t)d};
    qsort(r, n, sizeof *r, row_cmp);
    size_t u = 0;
    for (size_t i = 0; i < n; i++) {
        int dup = 0;
        if (i > 0) {
            dup = 1;
            for (size_t k = 0; k < d; k++) dup &= r[i].row[k] == r[i - 1].row[k];
        }
        if (!dup) uniq[u++] = r[i].idx;
    }
    /* the draw works on the unique rows in index order, so it does not depend on how coordinates sort */
    qsort(uniq, u, sizeof *uniq, u32_cmp);
    free(r);
    uint64_t s = seed;
    size_t k = m < u ? m : u;
    /* partial Fisher–Yates over the unique rows */
    for (size_t i = 0; i < k; i++) {
        size_t j = i + (size_t)(splitmix64_next(&s) % (uint64_t)(u - i));
        uint32_t t = uniq[i];
        uniq[i] = uniq[j];
        uniq[j] = t;
        idx[i] = uniq[i];
    }
    free(uniq);
    return k;
}
