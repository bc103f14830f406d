/* bands.c — difficulty order and band sampling (docs/algorithms.md §6.3). The localisation difficulty index is
 * D = 1/O; tasks are sorted by ascending D (easiest first), stably and tie-broken by task id, so every O = 0 task
 * sits at the hard end. Bands are intervals of the normalised rank, sampled per traversal by default. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "eval/protocol.h"

enum { EV_PURPOSE_BANDS = 3 };

const ev_band_t ev_paper_bands[6] = {
    {"0-20", EV_BAND_RANGE, 0, 20},   {"0-50", EV_BAND_RANGE, 0, 50},    {"0-100", EV_BAND_RANGE, 0, 100},
    {"50-100", EV_BAND_RANGE, 50, 100}, {"80-100", EV_BAND_RANGE, 80, 100}, {"NO", EV_BAND_NO_OVERLAP, 0, 0},
};

typedef struct key {
    double d; /* 1/O, +∞ for O = 0 */
    int group;
    uint32_t id;
} key_t_;

static int cmp_key(const void *a, const void *b)
{
    const key_t_ *x = a, *y = b;
    if (x->group != y->group) return x->group < y->group ? -1 : 1;
    if (x->d != y->d) return x->d < y->d ? -1 : 1; /* +∞ == +∞ falls through to the id */
    return (x->id > y->id) - (x->id < y->id);
}

pcanbnn_status_t ev_sort_by_difficulty(uint32_t *order, size_t *group_off, size_t *n_groups,
                                       const ev_tasks_t *tasks, int global)
{
    ARG_CHECK(order && group_off && n_groups && tasks, "ev_sort_by_difficulty: NULL argument");
    size_t n = tasks->n;
    key_t_ *k = malloc((n ? n : 1) * sizeof *k);
    if (!k) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "ev_sort_by_difficulty: %zu tasks", n);
    for (size_t t = 0; t < n; t++) {
        double o = tasks->overlap[t];
        if (isnan(o) || o < 0) {
            free(k);
            return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "ev_sort_by_difficulty: task %zu: overlap O = %g (need ≥ 0)",
                           t, o);
        }
        k[t].d = o > 0 ? 1.0 / o : INFINITY; /* LDI D = 1/O */
        k[t].group = global ? 0 : tasks->path[t];
        k[t].id = (uint32_t)t;
    }
    qsort(k, n, sizeof *k, cmp_key);
    size_t g = 0;
    group_off[0] = 0;
    for (size_t i = 0; i < n; i++) {
        order[i] = k[i].id;
        if (i > 0 && k[i].group != k[i - 1].group) group_off[++g] = i;
    }
    if (n) g++;
    group_off[g] = n;
    *n_groups = g;
    free(k);
    return PCANBNN_OK;
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

pcanbnn_status_t ev_band_select(uint32_t *sel, size_t *n_sel, const ev_tasks_t *tasks, const uint32_t *order,
                                const size_t *group_off, size_t n_groups, const ev_band_t *band,
                                size_t band_index, size_t per_group, uint64_t seed)
{
    ARG_CHECK(sel && n_sel && tasks && order && group_off && band, "ev_band_select: NULL argument");
    ARG_CHECK(band->kind == EV_BAND_NO_OVERLAP ||
                  (band->lo_pct >= 0 && band->lo_pct < band->hi_pct && band->hi_pct <= 100),
              "ev_band_select: band '%s': interval [%g, %g) %% is not inside [0, 100]", band->name, band->lo_pct,
              band->hi_pct);
    size_t total = 0;
    uint32_t *pool = malloc((tasks->n ? tasks->n : 1) * sizeof *pool);
    if (!pool) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "ev_band_select");
    for (size_t g = 0; g < n_groups; g++) {
        size_t m = group_off[g + 1] - group_off[g], c = 0;
        const uint32_t *s = order + group_off[g];
        if (band->kind == EV_BAND_NO_OVERLAP) {
            for (size_t i = 0; i < m; i++)
                if (tasks->overlap[s[i]] == 0) pool[c++] = s[i];
        } else {
            /* positions floor(lo·m/100) .. floor(hi·m/100) − 1: 600 tasks, [0, 20 %) = the first 120 */
            size_t lo = (size_t)floor(band->lo_pct * (double)m / 100.0 + 1e-9);
            size_t hi = (size_t)floor(band->hi_pct * (double)m / 100.0 + 1e-9);
            if (hi > m) hi = m;
            for (size_t i = lo; i < hi; i++) pool[c++] = s[i];
        }
        size_t take = c < per_group ? c : per_group;
        uint64_t rs = ev_stream(seed, EV_PURPOSE_BANDS, ((uint64_t)band_index << 32) | (uint64_t)g);
        for (size_t i = 0; i < take; i++) {
            size_t j = i + (size_t)ev_below(&rs, c - i);
            uint32_t tmp = pool[i];
            pool[i] = pool[j];
            pool[j] = tmp;
        }
        qsort(pool, take, sizeof *pool, cmp_u32);
        memcpy(sel + total, pool, take * sizeof *sel);
        total += take;
    }
    free(pool);
    *n_sel = total;
    return PCANBNN_OK;
}
