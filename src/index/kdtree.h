/* kdtree.h — the kd-tree search of real-valued maps, as a provider the core calls but does not implement
 * (internal). The core needs only a C toolchain, and the kd-trees are FLANN's (C++, in the full library:
 * linalg/flann_index.cpp), so the full library registers its implementation when it is loaded. Without a
 * provider (a program linking only the core) real-valued maps are searched exactly by brute force: AUTO picks
 * it, and asking for PCANBNN_SEARCH_KDTREE is refused with PCANBNN_ERR_UNSUPPORTED.
 *
 * A built tree is read-only: knn may run from several threads at once. build is called under the map's lazy
 * lock, so a provider whose build uses process-global state (FLANN seeds rand()) is serialised by the caller. */
#ifndef PCANBNN_INDEX_KDTREE_H
#define PCANBNN_INDEX_KDTREE_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct map_kdtree map_kdtree_t;

typedef struct map_kdtree_ops {
    const char *name;
    /* Build `trees` randomised kd-trees over data (n × dim row-major, borrowed: it must stay valid and unchanged
     * while the index exists); `seed` makes the build deterministic. */
    pcanbnn_status_t (*build)(map_kdtree_t **out, const float *data, size_t n, size_t dim, int trees,
                              unsigned seed);
    /* For each of nq queries (nq × dim), the knn nearest data rows: idx and dist (squared L2), nq × knn each,
     * ascending by distance; knn ≤ n; an index ≥ n marks "fewer than knn found". `checks` bounds the leaves
     * visited (0 = unlimited: exact). */
    pcanbnn_status_t (*knn)(const map_kdtree_t *t, uint32_t *idx, float *dist, const float *queries, size_t nq,
                            size_t knn, int checks);
    void (*destroy)(map_kdtree_t *t);
} map_kdtree_ops_t;

/* Register the provider (ops: static storage, never freed); the last registration wins. Thread-safe. */
void map_kdtree_provide(const map_kdtree_ops_t *ops);
/* The registered provider, or NULL. */
const map_kdtree_ops_t *map_kdtree_provider(void);

#ifdef __cplusplus
}
#endif

#endif
