/* session_features.c — a query from one frame's part descriptors: the rows the map's method uses (see
 * index/map_features.c), encoded or projected with the codec, then the code or vector query. */
#include <stdlib.h>

#include "core/error.h"
#include "index/map.h"
#include "index/map_features.h"
#include "search/session.h"

PCANBNN_API pcanbnn_status_t pcanbnn_session_query_features(pcanbnn_session_t *session, pcanbnn_codec_t *codec,
                                                            pcanbnn_result_t *results, size_t k, size_t *n_results,
                                                            const float *desc, size_t n_parts, size_t dim)
{
    ARG_CHECK(session && desc && n_results, "pcanbnn_session_query_features: NULL argument");
    const pcanbnn_map_t *m = session_map(session);
    ARG_CHECK(n_parts >= 1, "pcanbnn_session_query_features: no parts");
    unsigned d;
    pcanbnn_status_t st = mapf_check_codec(m, codec, dim, &d);
    if (st) return st;
    size_t pca = 0;
    if (codec) pcanbnn_codec_info(codec, NULL, &pca, NULL, NULL, NULL);
    uint32_t r = mapf_rows_of(m, (uint32_t)(n_parts > UINT32_MAX ? UINT32_MAX : n_parts));
    size_t vd = m->method == PCANBNN_METHOD_DCNN ? dim : d;
    uint32_t codes[MAP_MAX_PER_IMAGE];
    float *vecs = map_is_binary(m) ? NULL : malloc((size_t)r * vd * sizeof *vecs);
    float *scratch = pca && !map_is_binary(m) ? malloc((size_t)r * pca * sizeof *scratch) : NULL;
    if ((!map_is_binary(m) && !vecs) || (pca && !map_is_binary(m) && !scratch)) {
        free(vecs);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "query features: out of memory");
    }
    st = mapf_prepare_rows(m, codec, desc, r, dim, d, codes, vecs, scratch);
    if (!st)
        st = map_is_binary(m) ? pcanbnn_session_query_codes(session, results, k, n_results, codes, r)
                              : pcanbnn_session_query_vectors(session, results, k, n_results, vecs, r, vd);
    free(vecs);
    free(scratch);
    return st;
}
