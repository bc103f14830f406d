/* parts.c — the part set of one image (docs/algorithms.md §4.1): top windows by objectness, re-ranked by area, the
 * first n_keep, the whole image as part 0. */
#include "parts/parts.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "cv/proposals.h"

void parts_options_default(parts_options_t *opt)
{
    if (!opt) return;
    memset(opt, 0, sizeof *opt);
    opt->proposer = PARTS_EDGEBOXES;
    opt->n_candidates = 100;
    opt->n_keep = 20;
    opt->order = PARTS_AREA_DESC;
    opt->whole_image = 1;
    opt->min_box_area = 1000;
    opt->max_aspect_ratio = 3.0;
    opt->proposal_side = PARTS_DEFAULT_PROPOSAL_SIDE;
    opt->bing_model_dir = NULL;
}

pcanbnn_status_t parts_options_check(const parts_options_t *opt)
{
    ARG_CHECK(opt, "parts options: NULL");
    ARG_CHECK(opt->proposer == PARTS_EDGEBOXES || opt->proposer == PARTS_SELECTIVE_SEARCH ||
                  opt->proposer == PARTS_BING,
              "parts options: field 'proposer' = %d is unknown", (int)opt->proposer);
    ARG_CHECK(opt->n_candidates >= 1 && opt->n_candidates <= 100000,
              "parts options: field 'n_candidates' = %d, must be 1..100000", opt->n_candidates);
    ARG_CHECK(opt->n_keep >= 0 && opt->n_keep <= opt->n_candidates,
              "parts options: field 'n_keep' = %d, must be 0..n_candidates (%d)", opt->n_keep, opt->n_candidates);
    ARG_CHECK(opt->order == PARTS_AREA_DESC || opt->order == PARTS_AREA_ASC || opt->order == PARTS_SCORE,
              "parts options: field 'order' = %d is unknown", (int)opt->order);
    ARG_CHECK(opt->whole_image == 0 || opt->whole_image == 1, "parts options: field 'whole_image' = %d, must be 0 or 1",
              opt->whole_image);
    ARG_CHECK(opt->min_box_area >= 1, "parts options: field 'min_box_area' = %d, must be >= 1", opt->min_box_area);
    ARG_CHECK(opt->max_aspect_ratio >= 1.0 && isfinite(opt->max_aspect_ratio),
              "parts options: field 'max_aspect_ratio' = %g, must be >= 1", (double)opt->max_aspect_ratio);
    ARG_CHECK(opt->proposal_side == 0 || (opt->proposal_side >= 32 && opt->proposal_side <= 65536),
              "parts options: field 'proposal_side' = %d, must be 0 (full resolution) or 32..65536",
              opt->proposal_side);
    ARG_CHECK(opt->n_keep + opt->whole_image >= 1, "parts options: n_keep = 0 without the whole image gives no parts");
    if (opt->proposer == PARTS_BING)
        ARG_CHECK(opt->bing_model_dir && opt->bing_model_dir[0],
                  "parts options: proposer 'bing' needs field 'bing_model_dir' (the ObjNessB2W8* model folder)");
    return PCANBNN_OK;
}

int parts_max_count(const parts_options_t *opt) { return opt ? opt->n_keep + (opt->whole_image ? 1 : 0) : 0; }

typedef struct cand {
    int32_t x, y, w, h;
    int64_t area;
    float score;
    size_t index; /* position in the proposer's list */
} cand_t;

/* Comparators: a total order (the proposal index breaks every tie), so qsort's instability does not matter. */
static int tie_break(const cand_t *a, const cand_t *b)
{
    if (a->score != b->score) return a->score > b->score ? -1 : 1; /* the higher score first */
    return a->index < b->index ? -1 : a->index > b->index;         /* then the lower index */
}
static int cmp_area_desc(const void *pa, const void *pb)
{
    const cand_t *a = pa, *b = pb;
    if (a->area != b->area) return a->area > b->area ? -1 : 1;
    return tie_break(a, b);
}
static int cmp_area_asc(const void *pa, const void *pb)
{
    const cand_t *a = pa, *b = pb;
    if (a->area != b->area) return a->area < b->area ? -1 : 1;
    return tie_break(a, b);
}
static int cmp_score(const void *pa, const void *pb) { return tie_break(pa, pb); }

pcanbnn_status_t parts_select(const int32_t *cand, const float *score, size_t n_cand, int img_w, int img_h,
                              const parts_options_t *opt_in, int32_t *boxes, float *scores, size_t capacity,
                              int *n_out)
{
    parts_options_t def;
    const parts_options_t *opt = opt_in;
    if (!opt) {
        parts_options_default(&def);
        opt = &def;
    }
    pcanbnn_status_t st = parts_options_check(opt);
    if (st) return st;
    ARG_CHECK(cand || n_cand == 0, "parts_select: cand is NULL");
    ARG_CHECK(boxes && n_out, "parts_select: NULL output");
    ARG_CHECK(img_w >= 1 && img_h >= 1, "parts_select: image size %d x %d", img_w, img_h);
    ARG_CHECK(capacity >= (size_t)parts_max_count(opt), "parts_select: capacity %zu < %d parts", capacity,
              parts_max_count(opt));
    size_t want = (size_t)opt->n_candidates;
    cand_t *c = malloc((want ? want : 1) * sizeof *c);
    if (!c) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "parts_select: out of memory");
    size_t m = 0;
    for (size_t i = 0; i < n_cand && m < want; i++) {
        /* clip to the image, then the size and shape filters */
        int64_t x0 = cand[4 * i], y0 = cand[4 * i + 1];
        int64_t x1 = x0 + cand[4 * i + 2], y1 = y0 + cand[4 * i + 3];
        if (x0 < 0) x0 = 0;
        if (y0 < 0) y0 = 0;
        if (x1 > img_w) x1 = img_w;
        if (y1 > img_h) y1 = img_h;
        int64_t w = x1 - x0, h = y1 - y0;
        if (w <= 0 || h <= 0) continue;
        if (w * h < opt->min_box_area) continue;
        double ar = w > h ? (double)w / (double)h : (double)h / (double)w;
        if (ar > (double)opt->max_aspect_ratio * (1 + 1e-6)) continue;
        float s = score ? score[i] : 1.0f / (1.0f + (float)i);
        if (!isfinite(s)) s = -INFINITY;
        c[m++] = (cand_t){(int32_t)x0, (int32_t)y0, (int32_t)w, (int32_t)h, w * h, s, i};
    }
    switch (opt->order) {
    case PARTS_AREA_DESC: qsort(c, m, sizeof *c, cmp_area_desc); break;
    case PARTS_AREA_ASC: qsort(c, m, sizeof *c, cmp_area_asc); break;
    case PARTS_SCORE: qsort(c, m, sizeof *c, cmp_score); break;
    }
    int n = 0;
    if (opt->whole_image) {
        boxes[0] = 0;
        boxes[1] = 0;
        boxes[2] = img_w;
        boxes[3] = img_h;
        if (scores) scores[0] = INFINITY;
        n = 1;
    }
    for (size_t i = 0; i < m && i < (size_t)opt->n_keep; i++, n++) {
        boxes[4 * n] = c[i].x;
        boxes[4 * n + 1] = c[i].y;
        boxes[4 * n + 2] = c[i].w;
        boxes[4 * n + 3] = c[i].h;
        if (scores) scores[n] = c[i].score;
    }
    free(c);
    *n_out = n;
    return PCANBNN_OK;
}

pcanbnn_status_t parts_propose(const uint8_t *bgr, int w, int h, int stride, const parts_options_t *opt_in,
                               int32_t *boxes, float *scores, size_t capacity, int *n_out)
{
    parts_options_t def;
    const parts_options_t *opt = opt_in;
    if (!opt) {
        parts_options_default(&def);
        opt = &def;
    }
    pcanbnn_status_t st = parts_options_check(opt);
    if (st) return st;
    ARG_CHECK(bgr, "parts_propose: image is NULL");
    ARG_CHECK(w >= 1 && h >= 1 && stride >= 3 * w, "parts_propose: image %d x %d with stride %d", w, h, stride);
    ARG_CHECK(boxes && n_out, "parts_propose: NULL output");
    ARG_CHECK(capacity >= (size_t)parts_max_count(opt), "parts_propose: capacity %zu < %d parts", capacity,
              parts_max_count(opt));
    /* the proposer on a downscaled copy when the image is larger than proposal_side */
    const uint8_t *src = bgr;
    uint8_t *small = NULL;
    int sw = w, sh = h;
    size_t sstride = (size_t)stride;
    const int side = w > h ? w : h;
    if (opt->proposal_side > 0 && side > opt->proposal_side) {
        const double s = (double)opt->proposal_side / (double)side;
        sw = (int)lround(w * s);
        sh = (int)lround(h * s);
        if (sw < 1) sw = 1;
        if (sh < 1) sh = 1;
        sstride = (size_t)sw * 3;
        if (!(small = malloc(sstride * (size_t)sh)))
            return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "parts_propose: out of memory for a %d x %d copy", sw, sh);
        if ((st = cvp_downscale(bgr, w, h, (size_t)stride, small, sw, sh))) {
            free(small);
            return st;
        }
        src = small;
    }
    const double fx = (double)w / sw, fy = (double)h / sh;
    cvp_boxes_t b = {0};
    /* proposers already apply the size and shape filters (EdgeBoxes) or do not (Selective Search, BING): ask
     * the latter for more windows than needed so that n_candidates survive the filters */
    int ask = opt->n_candidates;
    switch (opt->proposer) {
    case PARTS_EDGEBOXES:
        /* EdgeBoxes' own area filter in the copy's pixels; parts_select applies the exact one at full scale */
        st = cvp_edgeboxes(src, sw, sh, sstride, ask, (float)(opt->min_box_area / (fx * fy)),
                           (float)opt->max_aspect_ratio, &b);
        break;
    case PARTS_SELECTIVE_SEARCH: st = cvp_selective_search(src, sw, sh, sstride, 1 << 30, &b); break;
    case PARTS_BING: st = cvp_bing(src, sw, sh, sstride, opt->bing_model_dir, 1 << 30, &b); break;
    }
    free(small);
    if (st) return st;
    if (src != bgr)
        for (size_t i = 0; i < b.n; i++) {
            int32_t *r = b.xywh + 4 * i;
            const long x0 = lround(r[0] * fx), y0 = lround(r[1] * fy);
            const long x1 = lround((r[0] + r[2]) * fx), y1 = lround((r[1] + r[3]) * fy);
            r[0] = (int32_t)x0;
            r[1] = (int32_t)y0;
            r[2] = (int32_t)(x1 - x0);
            r[3] = (int32_t)(y1 - y0);
        }
    st = parts_select(b.xywh, b.score, b.n, w, h, opt, boxes, scores, capacity, n_out);
    cvp_boxes_free(&b);
    return st;
}

const char *parts_proposer_name(parts_proposer_t p)
{
    switch (p) {
    case PARTS_EDGEBOXES: return "edgeboxes";
    case PARTS_SELECTIVE_SEARCH: return "selective-search";
    case PARTS_BING: return "bing";
    }
    return NULL;
}

pcanbnn_status_t parts_proposer_parse(const char *name, parts_proposer_t *out)
{
    ARG_CHECK(name && out, "parts_proposer_parse: NULL argument");
    if (strcmp(name, "edgeboxes") == 0) *out = PARTS_EDGEBOXES;
    else if (strcmp(name, "selective-search") == 0 || strcmp(name, "ss") == 0) *out = PARTS_SELECTIVE_SEARCH;
    else if (strcmp(name, "bing") == 0) *out = PARTS_BING;
    else
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT,
                       "unknown proposer '%s' (expected edgeboxes, selective-search or bing)", name);
    return PCANBNN_OK;
}
