/* metric.c — ranks with a tie rule, recognition-rate curves y(x) and Spearman's ρ (docs/algorithms.md §6.4–6.5). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "eval/protocol.h"

/* NaN sorts after every number and equals other NaNs: -1 if a better than b, 0 equal, 1 worse. */
static int cmp_score(double a, double b)
{
    int na = isnan(a), nb = isnan(b);
    if (na || nb) return na - nb;
    return (a > b) - (a < b);
}

ev_rank_t ev_rank_counts(const double *scores, size_t nd, size_t rel)
{
    ev_rank_t r = {0, 0};
    const double s = scores[rel];
    for (size_t i = 0; i < nd; i++) {
        if (i == rel) continue;
        int c = cmp_score(scores[i], s);
        if (c < 0)
            r.better++;
        else if (c == 0)
            r.equal++;
    }
    return r;
}

double ev_rank_value(ev_rank_t r, pcanbnn_ties_t ties)
{
    switch (ties) {
    case PCANBNN_TIES_OPTIMISTIC: return 1.0 + r.better;
    case PCANBNN_TIES_PESSIMISTIC: return 1.0 + r.better + r.equal;
    default: return 1.0 + r.better + 0.5 * r.equal; /* §6.5: expected rank under random tie breaking */
    }
}

double ev_rank_within(ev_rank_t r, size_t x, pcanbnn_ties_t ties)
{
    double b = r.better, e = r.equal, xd = (double)x;
    switch (ties) {
    case PCANBNN_TIES_OPTIMISTIC: return 1.0 + b <= xd ? 1.0 : 0.0;
    case PCANBNN_TIES_PESSIMISTIC: return 1.0 + b + e <= xd ? 1.0 : 0.0;
    default: {
        /* the relevant image takes one of the positions b+1 .. b+e+1 with equal probability */
        double p = (xd - b) / (e + 1.0);
        return p < 0 ? 0.0 : p > 1 ? 1.0 : p;
    }
    }
}

void ev_curve(double *y, size_t nd, const ev_rank_t *ranks, const uint32_t *sel, size_t n_sel,
              pcanbnn_ties_t ties)
{
    for (size_t x = 0; x < nd; x++) y[x] = 0;
    if (!n_sel) return;
    for (size_t i = 0; i < n_sel; i++) {
        ev_rank_t r = ranks[sel ? sel[i] : i];
        /* below the tie group nothing counts; within it a fraction; above it the whole task */
        for (size_t x = (size_t)r.better + 1; x <= nd; x++) y[x - 1] += ev_rank_within(r, x, ties);
    }
    for (size_t x = 0; x < nd; x++) y[x] /= (double)n_sel;
}

size_t ev_top_x(double p, size_t nd)
{
    double v = floor(p * (double)nd + 0.5);
    if (v < 1) v = 1;
    if (v > (double)nd) v = (double)nd;
    return (size_t)v;
}

pcanbnn_status_t ev_rank_all(ev_rank_t *ranks, const ev_tasks_t *tasks, ev_score_fn fn, void *user,
                             pcanbnn_progress_fn progress, void *progress_user, const char *stage)
{
    ARG_CHECK(ranks && tasks && fn, "ev_rank_all: NULL argument");
    double *scores = malloc(tasks->nd * sizeof *scores);
    if (!scores) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "ev_rank_all: %zu scores", tasks->nd);
    pcanbnn_status_t st = PCANBNN_OK;
    for (size_t t = 0; t < tasks->n; t++) {
        st = fn(user, t, tasks->query[t], tasks->cand + t * tasks->nd, tasks->nd, scores);
        if (st) break;
        ranks[t] = ev_rank_counts(scores, tasks->nd, 0); /* the relevant view is candidate 0 */
        if (progress && (t + 1 == tasks->n || (t & 31) == 31) &&
            progress(progress_user, stage ? stage : "rank", t + 1, tasks->n)) {
            st = err_set(PCANBNN_ERR_CANCELLED, "ev_rank_all: cancelled at task %zu", t + 1);
            break;
        }
    }
    free(scores);
    return st;
}

/* ---- Spearman ---- */

typedef struct idx_val {
    double v;
    size_t i;
} idx_val_t;

static int cmp_idx_val(const void *a, const void *b)
{
    const idx_val_t *x = a, *y = b;
    int c = cmp_score(x->v, y->v);
    if (c) return c;
    return (x->i > y->i) - (x->i < y->i);
}

int ev_average_ranks(double *r, const double *v, size_t n)
{
    idx_val_t *a = malloc((n ? n : 1) * sizeof *a);
    if (!a) return -1;
    for (size_t i = 0; i < n; i++) a[i] = (idx_val_t){v[i], i};
    qsort(a, n, sizeof *a, cmp_idx_val);
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && cmp_score(a[j].v, a[i].v) == 0) j++;
        double mean = 0.5 * (double)(i + 1 + j); /* mean of positions i+1 .. j */
        for (size_t k = i; k < j; k++) r[a[k].i] = mean;
        i = j;
    }
    free(a);
    return 0;
}

double ev_spearman(const double *a, const double *b, size_t n)
{
    if (n < 2) return NAN;
    double *ra = malloc(n * sizeof *ra), *rb = malloc(n * sizeof *rb);
    double rho = NAN;
    if (ra && rb && !ev_average_ranks(ra, a, n) && !ev_average_ranks(rb, b, n)) {
        /* Pearson correlation of the ranks (exact with ties, unlike 1 − 6Σd²/(n(n²−1))) */
        double ma = 0, mb = 0;
        for (size_t i = 0; i < n; i++) {
            ma += ra[i];
            mb += rb[i];
        }
        ma /= (double)n;
        mb /= (double)n;
        double sab = 0, saa = 0, sbb = 0;
        for (size_t i = 0; i < n; i++) {
            double da = ra[i] - ma, db = rb[i] - mb;
            sab += da * db;
            saa += da * da;
            sbb += db * db;
        }
        if (saa > 0 && sbb > 0) rho = sab / sqrt(saa * sbb);
    }
    free(ra);
    free(rb);
    return rho;
}
