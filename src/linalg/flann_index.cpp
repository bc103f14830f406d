/* flann_index.cpp — FLANN randomised kd-trees as the core's kd-tree provider (index/kdtree.h), registered when
 * the full library is loaded (a static constructor; static links pull this object in through
 * pcanbnn_flann_anchor, see the Makefile and pcanbnn.pc). Every body catches all exceptions and maps them to
 * PCANBNN_ERR_BACKEND (or _OUT_OF_MEMORY). */
#include "linalg/flann_index.h"

#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include <flann/flann.hpp>

#include "core/error.h"

struct map_kdtree {
    flann::Matrix<float> data;
    flann::Index<flann::L2<float>> *index = nullptr;
    size_t dim = 0;
};

static pcanbnn_status_t kdt_build(map_kdtree_t **out, const float *data, size_t n, size_t dim, int trees,
                                      unsigned seed)
{
    if (!out || !data || n == 0 || dim == 0 || trees < 1)
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "kd-tree: empty data or bad tree count");
    map_kdtree *t = nullptr;
    try {
        t = new map_kdtree;
        t->data = flann::Matrix<float>(const_cast<float *>(data), n, dim);
        t->dim = dim;
        /* FLANN draws its random split dimensions from rand(): seed it for a deterministic index. rand() is
         * process-global state, so concurrent builds are serialised by the caller (map lazy lock). */
        flann::seed_random(seed);
        t->index = new flann::Index<flann::L2<float>>(t->data, flann::KDTreeIndexParams(trees));
        t->index->buildIndex();
        *out = t;
        return PCANBNN_OK;
    } catch (const std::bad_alloc &) {
        if (t) delete t->index;
        delete t;
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "kd-tree: out of memory for %zu × %zu vectors", n, dim);
    } catch (const std::exception &e) {
        if (t) delete t->index;
        delete t;
        return err_set(PCANBNN_ERR_BACKEND, "kd-tree: FLANN build failed: %s", e.what());
    } catch (...) {
        if (t) delete t->index;
        delete t;
        return err_set(PCANBNN_ERR_BACKEND, "kd-tree: FLANN build failed");
    }
}

static pcanbnn_status_t kdt_knn(const map_kdtree_t *t, uint32_t *idx, float *dist, const float *queries,
                                    size_t nq, size_t knn, int checks)
{
    if (!t || !idx || !dist || !queries || knn == 0 || knn > t->data.rows)
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "kd-tree: bad search arguments (knn %zu of %zu)", knn,
                       t ? (size_t)t->data.rows : (size_t)0);
    try {
        std::vector<size_t> ix(nq * knn);
        flann::Matrix<float> q(const_cast<float *>(queries), nq, t->dim);
        flann::Matrix<size_t> mi(ix.data(), nq, knn);
        flann::Matrix<float> md(dist, nq, knn);
        /* unlimited checks: FLANN's own "unlimited" searches only the first tree (and says so on stderr); the
         * best-bin-first search with no check limit prunes only by distance, so it is exact over every tree */
        flann::SearchParams sp(checks > 0 ? checks : std::numeric_limits<int>::max());
        sp.cores = 1; /* callers parallelise over sessions; FLANN must not start its own threads */
        sp.sorted = true;
        t->index->knnSearch(q, mi, md, knn, sp);
        for (size_t i = 0; i < nq * knn; i++) idx[i] = (uint32_t)ix[i];
        return PCANBNN_OK;
    } catch (const std::bad_alloc &) {
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "kd-tree: out of memory in search");
    } catch (const std::exception &e) {
        return err_set(PCANBNN_ERR_BACKEND, "kd-tree: FLANN search failed: %s", e.what());
    } catch (...) {
        return err_set(PCANBNN_ERR_BACKEND, "kd-tree: FLANN search failed");
    }
}

static void kdt_destroy(map_kdtree_t *t)
{
    if (!t) return;
    try {
        delete t->index;
    } catch (...) {
    }
    delete t;
}

static const map_kdtree_ops_t flann_ops = {"flann", kdt_build, kdt_knn, kdt_destroy};

/* Referenced by static links (-Wl,-u,pcanbnn_flann_anchor) so that this object, and its constructor, are linked. */
extern "C" const int pcanbnn_flann_anchor = 1;

__attribute__((constructor)) static void flann_register(void) { map_kdtree_provide(&flann_ops); }
