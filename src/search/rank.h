/* rank.h — ranking by ascending score with a defined tie rule (docs/algorithms.md §6.5), and top-k selection
 * (internal). Integer scores (binary maps, bounded by 32 codes × 32 bits) use a histogram: selection and every
 * rank are O(n + range). Real scores use a bounded heap and one counting pass. */
#ifndef PCANBNN_SEARCH_RANK_H
#define PCANBNN_SEARCH_RANK_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn/core.h"

/* Largest integer score: 32 query codes × 32 bits. */
#define RANK_MAX_SCORE 1024u

/* Rank from #better (strictly lower score) and #equal (same score, the image itself included, ≥ 1). */
double rank_from_counts(uint64_t better, uint64_t equal, pcanbnn_ties_t ties);

/* hist[s] = #images with score s, for s ≤ max_score (hist has max_score + 1 entries); scores ≤ max_score. */
void rank_hist_u32(uint32_t *hist, uint32_t max_score, const uint32_t *scores, uint32_t n);
/* #images with score < s, from a histogram. */
uint64_t rank_below(const uint32_t *hist, uint32_t s);

/* The k best of n integer scores by (score, index): idx[0 .. return value). hist as from rank_hist_u32. */
size_t rank_topk_u32(uint32_t *idx, size_t k, const uint32_t *scores, uint32_t n, const uint32_t *hist,
                     uint32_t max_score);
/* Same over a sparse set: distinct ids[0..m) with image id's score in sc[id]; hist counts every image (also
 * those outside the set, which must all score above the set's scores). idx_score receives the scores. Returns
 * fewer than k when the set is exhausted. */
size_t rank_topk_sparse(uint32_t *idx, uint32_t *idx_score, size_t k, const uint32_t *ids, const uint32_t *sc,
                        uint32_t m, const uint32_t *hist, uint32_t max_score);
/* The k best of n real scores by (score, index): idx[0 .. return value), ascending. */
size_t rank_topk_f64(uint32_t *idx, size_t k, const double *scores, uint32_t n);
/* #better and #equal of score s among n real scores. */
void rank_count_f64(uint64_t *better, uint64_t *equal, double s, const double *scores, uint32_t n);

#endif
