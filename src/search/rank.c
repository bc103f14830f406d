/* rank.c — tie rule and top-k selection (see rank.h). */
#include "search/rank.h"

#include <stdlib.h>
#include <string.h>

double rank_from_counts(uint64_t better, uint64_t equal, pcanbnn_ties_t ties)
{
    switch (ties) {
    case PCANBNN_TIES_OPTIMISTIC: return 1.0 + (double)better;
    case PCANBNN_TIES_PESSIMISTIC: return (double)better + (double)(equal ? equal : 1);
    case PCANBNN_TIES_EXPECTED: break;
    }
    /* expected rank under uniformly random tie breaking: 1 + #better + #(equal, excluding self)/2. `equal` counts
     * the image itself, so it is at least 1 for a real score; a score equal to nothing (NaN) ties with none
     * rather than wrapping equal - 1 to 2^64 - 1. */
    return 1.0 + (double)better + 0.5 * (double)(equal ? equal - 1 : 0);
}

void rank_hist_u32(uint32_t *hist, uint32_t max_score, const uint32_t *scores, uint32_t n)
{
    memset(hist, 0, ((size_t)max_score + 1) * sizeof *hist);
    for (uint32_t j = 0; j < n; j++) hist[scores[j]]++;
}

uint64_t rank_below(const uint32_t *hist, uint32_t s)
{
    uint64_t c = 0;
    for (uint32_t t = 0; t < s; t++) c += hist[t];
    return c;
}

typedef struct {
    uint32_t score, id;
} pair_t;

static int cmp_pair(const void *a, const void *b)
{
    const pair_t *x = a, *y = b;
    if (x->score != y->score) return x->score < y->score ? -1 : 1;
    return (x->id > y->id) - (x->id < y->id);
}

size_t rank_topk_u32(uint32_t *idx, size_t k, const uint32_t *scores, uint32_t n, const uint32_t *hist,
                     uint32_t max_score)
{
    if (k > n) k = n;
    if (k == 0 || max_score > RANK_MAX_SCORE) return 0;
    /* threshold t: #(score < t) < k ≤ #(score ≤ t) */
    uint64_t below = 0;
    uint32_t t = 0;
    while (t <= max_score && below + hist[t] < k) below += hist[t++];
    /* counting sort of the selected images: bucket s starts at pos[s]; index order is kept inside a bucket */
    uint32_t pos[RANK_MAX_SCORE + 1];
    size_t eq_left = k - (size_t)below, o = 0;
    for (uint32_t s = 0; s <= t; s++) {
        pos[s] = (uint32_t)o;
        o += s < t ? hist[s] : eq_left;
    }
    for (uint32_t j = 0; j < n; j++) {
        uint32_t s = scores[j];
        if (s < t) {
            idx[pos[s]++] = j;
        } else if (s == t && eq_left) {
            idx[pos[s]++] = j;
            eq_left--;
        }
    }
    return k;
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

size_t rank_topk_sparse(uint32_t *idx, uint32_t *idx_score, size_t k, const uint32_t *ids, const uint32_t *sc,
                        uint32_t m, const uint32_t *hist, uint32_t max_score)
{
    if (k == 0 || m == 0) return 0;
    /* threshold t over all images (hist): everything scoring below t is selected, then ties at t by index;
     * only the candidates are sorted, never the whole touched set */
    uint64_t below = 0;
    uint32_t t = 0;
    while (t <= max_score && below + hist[t] < k) below += hist[t++];
    pair_t *low = malloc(((size_t)(below < m ? below : m) + 1) * sizeof *low);
    uint32_t *tie = malloc(((size_t)(t <= max_score ? hist[t] : 0) + 1) * sizeof *tie);
    if (!low || !tie) {
        free(low);
        free(tie);
        return 0;
    }
    size_t nl = 0, nt = 0;
    for (uint32_t i = 0; i < m; i++) {
        uint32_t j = ids[i], v = sc[j];
        if (v < t) low[nl++] = (pair_t){v, j};
        else if (v == t) tie[nt++] = j;
    }
    qsort(low, nl, sizeof *low, cmp_pair);
    qsort(tie, nt, sizeof *tie, cmp_u32);
    size_t got = 0;
    for (size_t i = 0; i < nl && got < k; i++, got++) {
        idx[got] = low[i].id;
        idx_score[got] = low[i].score;
    }
    for (size_t i = 0; i < nt && got < k; i++, got++) {
        idx[got] = tie[i];
        idx_score[got] = t;
    }
    free(low);
    free(tie);
    return got;
}

/* max-heap on (score, index) holding the k best so far */
static int worse(const double *s, uint32_t a, uint32_t b) { return s[a] > s[b] || (s[a] == s[b] && a > b); }

static void sift_down(uint32_t *h, size_t n, size_t i, const double *s)
{
    for (;;) {
        size_t l = 2 * i + 1, r = l + 1, w = i;
        if (l < n && worse(s, h[l], h[w])) w = l;
        if (r < n && worse(s, h[r], h[w])) w = r;
        if (w == i) return;
        uint32_t t = h[i];
        h[i] = h[w];
        h[w] = t;
        i = w;
    }
}

size_t rank_topk_f64(uint32_t *idx, size_t k, const double *scores, uint32_t n)
{
    if (k > n) k = n;
    if (k == 0) return 0;
    for (size_t i = 0; i < k; i++) idx[i] = (uint32_t)i;
    for (size_t i = k / 2; i-- > 0;) sift_down(idx, k, i, scores);
    for (uint32_t j = (uint32_t)k; j < n; j++) {
        if (worse(scores, idx[0], j)) {
            idx[0] = j;
            sift_down(idx, k, 0, scores);
        }
    }
    /* heap sort: repeatedly move the worst to the end */
    for (size_t m = k; m > 1; m--) {
        uint32_t t = idx[0];
        idx[0] = idx[m - 1];
        idx[m - 1] = t;
        sift_down(idx, m - 1, 0, scores);
    }
    return k;
}

void rank_count_f64(uint64_t *better, uint64_t *equal, double s, const double *scores, uint32_t n)
{
    uint64_t b = 0, e = 0;
    for (uint32_t j = 0; j < n; j++) {
        b += scores[j] < s;
        e += scores[j] == s;
    }
    *better = b;
    *equal = e;
}
