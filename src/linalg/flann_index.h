/* flann_index.h — approximate k-nearest-neighbour search over float vectors (squared L2) with FLANN's randomised
 * kd-trees, behind a C interface (internal). Used by the real-valued map baselines (bodf, dcnn, pca*) when a map
 * is too large for exact search. A built index is read-only: kdt_knn may run from several threads at once. */
#ifndef PCANBNN_LINALG_FLANN_INDEX_H
#define PCANBNN_LINALG_FLANN_INDEX_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct map_kdtree map_kdtree_t;

/* Build `trees` randomised kd-trees over data (n × dim row-major, borrowed: it must stay valid and unchanged while
 * the index exists). `seed` makes the build deterministic. */
pcanbnn_status_t kdt_build(map_kdtree_t **out, const float *data, size_t n, size_t dim, int trees, unsigned seed);
/* For each of nq queries (nq × dim), the knn nearest data rows: idx and dist (squared L2), nq × knn each,
 * ascending by distance; knn ≤ n. `checks` bounds the leaves visited (accuracy vs time; 0 = unlimited: exact). */
pcanbnn_status_t kdt_knn(const map_kdtree_t *t, uint32_t *idx, float *dist, const float *queries, size_t nq,
                         size_t knn, int checks);
void kdt_destroy(map_kdtree_t *t);

#ifdef __cplusplus
}
#endif

#endif
