/* flann_index.h — approximate k-nearest-neighbour search over float vectors (squared L2) with FLANN's randomised
 * kd-trees: the kd-tree provider of index/kdtree.h (internal). Used by the real-valued map baselines (bodf, dcnn,
 * pca*) when a map is too large for exact search. */
#ifndef PCANBNN_LINALG_FLANN_INDEX_H
#define PCANBNN_LINALG_FLANN_INDEX_H

#include <stddef.h>
#include <stdint.h>

#include "index/kdtree.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The provider's functions are static in flann_index.cpp; it registers them with map_kdtree_provide(). */
extern const int pcanbnn_flann_anchor;

#ifdef __cplusplus
}
#endif

#endif
