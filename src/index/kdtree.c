/* kdtree.c — the registered kd-tree provider (see kdtree.h). */
#include "index/kdtree.h"

#include <stdatomic.h>

static _Atomic(const map_kdtree_ops_t *) provider;

void map_kdtree_provide(const map_kdtree_ops_t *ops) { atomic_store(&provider, ops); }

const map_kdtree_ops_t *map_kdtree_provider(void) { return atomic_load(&provider); }
