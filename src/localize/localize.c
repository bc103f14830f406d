/* localize.c — the localizer: an image (file or frame) or one image's descriptors to the ranked map images, through
 * the model (cnn/), the part proposer (parts/), the codec (encode/) and a session (search/). It holds the one
 * session and the descriptor scratch of one thread. */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/clock.h"
#include "core/error.h"
#include "index/map.h"
#include "pcanbnn.h"

struct pcanbnn_localizer {
    const pcanbnn_map_t *map;
    pcanbnn_model_t *model;       /* borrowed, may be NULL */
    const pcanbnn_parts_t *parts; /* borrowed, may be NULL */
    pcanbnn_codec_t *codec;       /* borrowed or owned (own_codec), may be NULL (dcnn) */
    int own_codec;
    pcanbnn_session_t *session;
    size_t dim, capacity; /* descriptor length of the model; parts per image */
    float *desc;          /* capacity × dim */
    int32_t *boxes;       /* capacity × 4 */
    pcanbnn_localize_stats_t stats;
};


PCANBNN_API void pcanbnn_localizer_destroy(pcanbnn_localizer_t *loc)
{
    if (!loc) return;
    pcanbnn_session_destroy(loc->session);
    if (loc->own_codec) pcanbnn_codec_destroy(loc->codec);
    free(loc->desc);
    free(loc->boxes);
    free(loc);
}

/* The map's recorded model against the one given (none recorded: nothing to check). */
static pcanbnn_status_t check_model(const pcanbnn_map_t *map, const pcanbnn_model_t *model,
                                    const pcanbnn_parts_t *parts)
{
    pcanbnn_model_identity_t got;
    if (!model || !map->has_model) return PCANBNN_OK;
    (void)parts; /* proposers are not part of the model's identity */
    pcanbnn_status_t st = pcanbnn_model_identity(model, NULL, &got);
    return st ? st : pcanbnn_model_identity_check(&map->model, &got);
}

PCANBNN_API pcanbnn_status_t pcanbnn_localizer_create(pcanbnn_localizer_t **out, const pcanbnn_map_t *map,
                                                      pcanbnn_model_t *model, const pcanbnn_parts_t *parts,
                                                      pcanbnn_codec_t *codec)
{
    ARG_CHECK(out && map, "pcanbnn_localizer_create: NULL argument");
    pcanbnn_status_t st = check_model(map, model, parts);
    if (st) return st;
    pcanbnn_localizer_t *l = calloc(1, sizeof *l);
    if (!l) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "localizer: out of memory");
    l->map = map;
    l->model = model;
    l->parts = parts;
    l->codec = codec;
    if (!codec && map->codec_size) {
        st = pcanbnn_codec_load_memory(&l->codec, map->ctx, map->codec, map->codec_size);
        if (st) st = err_prefix(st, "the codec embedded in the map");
        l->own_codec = !st;
    }
    if (!st && !l->codec && map->method != PCANBNN_METHOD_DCNN) {
        char m[32];
        pcanbnn_method_format(map->method, map_is_binary(map) ? map->bits : map->dim, m, sizeof m);
        st = err_set(PCANBNN_ERR_INVALID_ARGUMENT, "localizer: a %s map needs a codec, and the map has none embedded",
                     m);
    }
    if (!st && model) {
        l->dim = pcanbnn_model_dim(model);
        size_t D = 0;
        if (l->codec) pcanbnn_codec_info(l->codec, &D, NULL, NULL, NULL, NULL);
        if (l->codec && D != l->dim)
            st = err_set(PCANBNN_ERR_INVALID_ARGUMENT,
                         "localizer: the model '%s' makes %zu-dimensional descriptors, the codec takes %zu",
                         pcanbnn_model_name(model), l->dim, D);
        l->capacity = parts ? pcanbnn_parts_max(parts) : 1;
        if (!st && (!(l->desc = malloc(l->capacity * l->dim * sizeof *l->desc)) ||
                    !(l->boxes = malloc(l->capacity * 4 * sizeof *l->boxes))))
            st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "localizer: out of memory for %zu descriptors", l->capacity);
    }
    if (!st) st = pcanbnn_session_create(&l->session, map);
    if (st) {
        pcanbnn_localizer_destroy(l);
        return st;
    }
    *out = l;
    return PCANBNN_OK;
}

PCANBNN_API pcanbnn_session_t *pcanbnn_localizer_session(pcanbnn_localizer_t *loc)
{
    return loc ? loc->session : NULL;
}

PCANBNN_API pcanbnn_codec_t *pcanbnn_localizer_codec(pcanbnn_localizer_t *loc) { return loc ? loc->codec : NULL; }

PCANBNN_API pcanbnn_status_t pcanbnn_localizer_stats(const pcanbnn_localizer_t *loc,
                                                     pcanbnn_localize_stats_t *stats)
{
    ARG_CHECK(loc && stats, "pcanbnn_localizer_stats: NULL argument");
    *stats = loc->stats;
    return PCANBNN_OK;
}

/* The search of one image's descriptors; seconds_features is the caller's. */
static pcanbnn_status_t search(pcanbnn_localizer_t *loc, pcanbnn_result_t *results, size_t k, size_t *n_results,
                               const float *desc, size_t n_parts, size_t dim, double seconds_features)
{
    double t0 = clock_now_s();
    pcanbnn_status_t st =
        pcanbnn_session_query_features(loc->session, loc->codec, results, k, n_results, desc, n_parts, dim);
    if (st) return st;
    loc->stats.parts = n_parts;
    loc->stats.seconds_features = seconds_features;
    loc->stats.seconds_search = clock_now_s() - t0;
    return PCANBNN_OK;
}

PCANBNN_API pcanbnn_status_t pcanbnn_localizer_query_descriptors(pcanbnn_localizer_t *loc, pcanbnn_result_t *results,
                                                                 size_t k, size_t *n_results, const float *desc,
                                                                 size_t n_parts, size_t dim)
{
    ARG_CHECK(loc && results && n_results && desc, "pcanbnn_localizer_query_descriptors: NULL argument");
    ARG_CHECK(k >= 1 && n_parts >= 1, "pcanbnn_localizer_query_descriptors: k = %zu, %zu parts (need ≥ 1 each)", k,
              n_parts);
    return search(loc, results, k, n_results, desc, n_parts, dim, 0.0);
}

static pcanbnn_status_t need_model(const pcanbnn_localizer_t *loc, const char *who)
{
    if (loc->model) return PCANBNN_OK;
    return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s: the localizer was made without a model (descriptors only)",
                   who);
}

PCANBNN_API pcanbnn_status_t pcanbnn_localizer_query_image(pcanbnn_localizer_t *loc, pcanbnn_result_t *results,
                                                           size_t k, size_t *n_results, const char *path)
{
    ARG_CHECK(loc && results && n_results && path, "pcanbnn_localizer_query_image: NULL argument");
    ARG_CHECK(k >= 1, "pcanbnn_localizer_query_image: k = 0");
    pcanbnn_status_t st = need_model(loc, "pcanbnn_localizer_query_image");
    if (st) return st;
    size_t n_parts = 0;
    double t0 = clock_now_s();
    st = pcanbnn_extract_image(loc->model, loc->parts, path, loc->desc, loc->boxes, loc->capacity, &n_parts, NULL);
    if (st) return st;
    return search(loc, results, k, n_results, loc->desc, n_parts, loc->dim, clock_now_s() - t0);
}

PCANBNN_API pcanbnn_status_t pcanbnn_localizer_query_frame(pcanbnn_localizer_t *loc, pcanbnn_result_t *results,
                                                           size_t k, size_t *n_results, const uint8_t *bgr, int width,
                                                           int height, size_t stride)
{
    ARG_CHECK(loc && results && n_results && bgr, "pcanbnn_localizer_query_frame: NULL argument");
    ARG_CHECK(k >= 1, "pcanbnn_localizer_query_frame: k = 0");
    pcanbnn_status_t st = need_model(loc, "pcanbnn_localizer_query_frame");
    if (st) return st;
    size_t n_parts = 0;
    double t0 = clock_now_s();
    st = pcanbnn_extract_frame(loc->model, loc->parts, bgr, width, height, stride, loc->desc, loc->boxes,
                               loc->capacity, &n_parts);
    if (st) return st;
    return search(loc, results, k, n_results, loc->desc, n_parts, loc->dim, clock_now_s() - t0);
}
