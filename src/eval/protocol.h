/* protocol.h — the paper's evaluation protocol, testable on its own (internal; docs/algorithms.md §6).
 *
 * Input: n views (pose + traversal id) and, later, one overlap O per task. Nothing here reads images or runs a
 * method: a method is a callback that scores the N^D candidate images of a task (lower = better).
 *
 *   tasks   ev_tasks_make:   N^E tasks; task t has a query view, a relevant view (nearest viewpoint position
 *                            with |Δheading| < T^θ, from another traversal by default) and N^D − 1 distractors
 *                            (|Δheading| ≥ T^θ or viewing areas disjoint), drawn with a fixed seed.
 *   ranks   ev_rank_counts:  per task and method, #better and #equal-others of the relevant image; from those the
 *                            expected / optimistic / pessimistic rank (§6.5).
 *   curves  ev_curve_*:      y(x) for x = 1..N^D, the fraction of tasks whose relevant image lies in the top x,
 *                            counting ties fractionally under the expected rule (random tie breaking).
 *   bands   ev_band_select:  tasks sorted by LDI D = 1/O (stable, tie-broken by task id) per traversal (or
 *                            globally), sampled inside a normalised-rank interval; the "NO" set (O = 0).
 *   stats   ev_spearman:     Spearman's rank correlation with average ranks for ties.
 *
 * Randomness: splitmix64 streams keyed by (seed, purpose, index), so one task's draw never depends on another's
 * and results are identical across thread counts and runs. */
#ifndef PCANBNN_EVAL_PROTOCOL_H
#define PCANBNN_EVAL_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

#include "core/rng.h"
#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- deterministic random numbers ---- */

/* splitmix64 (core/rng.h): ev_mix64 its mixer, ev_next one step of a stream */
static inline uint64_t ev_mix64(uint64_t z) { return splitmix64_mix(z); }
static inline uint64_t ev_next(uint64_t *state) { return splitmix64_next(state); }
/* A stream keyed by (seed, purpose, index). */
static inline uint64_t ev_stream(uint64_t seed, uint64_t purpose, uint64_t index)
{
    return ev_mix64(ev_mix64(seed ^ ev_mix64(purpose)) ^ index);
}
/* Uniform integer in [0, n) (n ≥ 1), unbiased by rejection. */
static inline uint64_t ev_below(uint64_t *state, uint64_t n)
{
    uint64_t lim = UINT64_MAX - UINT64_MAX % n;
    uint64_t r;
    do r = ev_next(state);
    while (r >= lim);
    return r % n;
}
/* Uniform double in [0, 1). */
static inline double ev_uniform(uint64_t *state) { return (double)(ev_next(state) >> 11) * 0x1.0p-53; }

/* ---- tasks ---- */

typedef struct ev_task_opts {
    size_t n_tasks;         /* N^E wanted (default 1800); fewer when fewer views qualify as queries */
    size_t n_candidates;    /* N^D (default 100): the relevant image + N^D − 1 distractors */
    double heading_deg;     /* T^θ (default 90): relevant needs |Δ| < T^θ, a distractor |Δ| ≥ T^θ or no overlap */
    double apex_deg, leg_m; /* viewing-area triangle (40°, 50 m) */
    int same_traversal;     /* 0 (default): relevant and distractors come from traversals other than the query's;
                               1: from any view except the query itself */
    uint64_t seed;          /* default 1 */
} ev_task_opts_t;

void ev_task_opts_init(ev_task_opts_t *o);

/* Tasks in struct-of-arrays form. Task ids are 0 .. n-1, ordered by (query traversal, query view index).
 * cand[t·nd + 0] is the relevant view, cand[t·nd + 1 .. nd) the distractors in ascending view order. */
typedef struct ev_tasks {
    size_t n;           /* N^E made */
    size_t nd;          /* N^D */
    size_t n_paths;     /* distinct query traversals */
    uint32_t *query;    /* n view indices */
    uint32_t *relevant; /* n view indices (= cand[t·nd]) */
    uint32_t *cand;     /* n × nd view indices */
    int *path;          /* n: traversal of the query */
    double *overlap;    /* n: O of (query, relevant); NAN until set by the caller */
    size_t n_no_relevant;   /* views that could not be queries: no relevant image */
    size_t n_few_distract;  /* views that could not be queries: fewer than N^D − 1 distractors */
} ev_tasks_t;

/* Make tasks over views[0 .. n_views) (borrowed; image fields unused). Fails with INVALID_ARGUMENT when no view
 * qualifies as a query, naming why (e.g. too few distractors for N^D). Queries: each view at most once; the
 * wanted N^E is split evenly over the traversals (a traversal with fewer qualifying views gives all it has), and
 * each traversal's queries are a seeded random subset. out is filled only on success (ev_tasks_free). */
pcanbnn_status_t ev_tasks_make(ev_tasks_t *out, const pcanbnn_view_t *views, size_t n_views,
                               const ev_task_opts_t *opts);
void ev_tasks_free(ev_tasks_t *t);

/* 1 when view d is an admissible distractor for query q under opts (|Δheading| ≥ T^θ or disjoint areas). */
int ev_is_distractor(const pcanbnn_view_t *q, const pcanbnn_view_t *d, const ev_task_opts_t *opts);

/* ---- ranks and curves ---- */

/* Counts of the relevant image's competitors: better = candidates with a strictly lower score, equal = other
 * candidates with the same score. NaN scores count as worse than any number and equal to each other. */
typedef struct ev_rank {
    uint32_t better;
    uint32_t equal;
} ev_rank_t;

/* scores[0 .. nd) of one task, the relevant candidate at index rel. */
ev_rank_t ev_rank_counts(const double *scores, size_t nd, size_t rel);
/* Rank under a tie rule: expected 1 + b + e/2, optimistic 1 + b, pessimistic 1 + b + e. */
double ev_rank_value(ev_rank_t r, pcanbnn_ties_t ties);
/* P(rank ≤ x) under the rule: expected = clamp((x − b)/(e + 1), 0, 1) (uniform over the tie group's positions),
 * optimistic = [1 + b ≤ x], pessimistic = [1 + b + e ≤ x]. */
double ev_rank_within(ev_rank_t r, size_t x, pcanbnn_ties_t ties);

/* y(x) for x = 1..nd: y[x−1] = mean over the given tasks of ev_rank_within(rank, x). n_sel = 0 gives zeros. */
void ev_curve(double *y, size_t nd, const ev_rank_t *ranks, const uint32_t *sel, size_t n_sel,
              pcanbnn_ties_t ties);
/* x for "top p of the list": max(1, round(p · nd)), p in (0, 1]. */
size_t ev_top_x(double p, size_t nd);

/* Score callback: scores[0 .. nd) of the candidate views cand[0 .. nd) of task t whose query is view `query`
 * (lower = better). */
typedef pcanbnn_status_t (*ev_score_fn)(void *user, size_t t, size_t query, const uint32_t *cand, size_t nd,
                                        double *scores);
/* ranks[0 .. tasks->n) of one method over all tasks. progress (may be NULL) gets (stage, done, total). */
pcanbnn_status_t ev_rank_all(ev_rank_t *ranks, const ev_tasks_t *tasks, ev_score_fn fn, void *user,
                             pcanbnn_progress_fn progress, void *progress_user, const char *stage);

/* ---- difficulty bands ---- */

typedef enum ev_band_kind { EV_BAND_RANGE = 0, EV_BAND_NO_OVERLAP = 1 } ev_band_kind_t;

typedef struct ev_band {
    const char *name;    /* "0-20", ..., "NO" */
    ev_band_kind_t kind;
    double lo_pct, hi_pct; /* normalised-rank interval [lo, hi) in % (RANGE) */
} ev_band_t;

/* The paper's six bands: 0-20, 0-50, 0-100, 50-100, 80-100 and NO. */
extern const ev_band_t ev_paper_bands[6];

/* order[0 .. n) = task ids sorted by D = 1/O ascending (O = 0 → D = +∞, O NaN is an error), stable and
 * tie-broken by task id, within each path (global = 0: path after path in ascending path id) or over all tasks
 * (global = 1). group_off receives n_groups + 1 offsets into order (n_groups = paths, or 1); capacity of
 * group_off ≥ tasks->n_paths + 1. */
pcanbnn_status_t ev_sort_by_difficulty(uint32_t *order, size_t *group_off, size_t *n_groups,
                                       const ev_tasks_t *tasks, int global);

/* Sample a band: in each group, the sorted tasks with normalised rank k/m in [lo, hi) (k = 0-based position,
 * m = group size; i.e. positions floor(lo·m/100) .. floor(hi·m/100) − 1) or, for NO, the tasks with O = 0; from
 * those, min(per_group, count) tasks without replacement, seeded by (seed, band index, group). sel receives the
 * chosen task ids (ascending within each group); capacity ≥ per_group × n_groups. */
pcanbnn_status_t ev_band_select(uint32_t *sel, size_t *n_sel, const ev_tasks_t *tasks, const uint32_t *order,
                                const size_t *group_off, size_t n_groups, const ev_band_t *band,
                                size_t band_index, size_t per_group, uint64_t seed);

/* ---- statistics ---- */

/* Spearman's ρ of (a[i], b[i]), i < n, with average ranks for ties; NaN when n < 2 or either side is constant. */
double ev_spearman(const double *a, const double *b, size_t n);
/* Average 1-based ranks of v[0 .. n) (ties share the mean of their positions) into r. Returns 0, or -1 on OOM. */
int ev_average_ranks(double *r, const double *v, size_t n);

#ifdef __cplusplus
}
#endif

#endif
