/* parts.h — the scene parts of one image (internal interface of src/parts/).
 *
 * docs/algorithms.md §4.1: take the top `n_candidates` (100) proposal windows by objectness score, re-rank them by box
 * area (descending by default; ties go to the higher score, then the lower proposal index), keep the first
 * `n_keep` (20), and put the whole image in front as part 0: at most n_keep + 1 = 21 boxes, fewer when the
 * proposer yields fewer windows.
 *
 * Proposers (src/cv/proposals.h does the OpenCV work):
 *  - PARTS_EDGEBOXES (default): EdgeBoxes on the Sobel gradient magnitude with the orientation map of §4.3;
 *    model-free and deterministic. Its scores are EdgeBoxes' objectness scores.
 *  - PARTS_SELECTIVE_SEARCH: Selective Search, fast mode. It has no scores: the proposal order is the score
 *    (the first window ranks highest), so "top 100" = the first 100 windows.
 *  - PARTS_BING: OpenCV's ObjectnessBING with the trained model files in `bing_model_dir` (e.g. Debian's
 *    /usr/share/doc/opencv-doc/examples/saliency/ObjectnessTrainedModel). A wrong folder is an error.
 *
 * Threading: parts_propose is reentrant (no shared state); one call per image. */
#ifndef PCANBNN_PARTS_H
#define PCANBNN_PARTS_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum parts_proposer {
    PARTS_EDGEBOXES = 0,
    PARTS_SELECTIVE_SEARCH = 1,
    PARTS_BING = 2
} parts_proposer_t;

/* Order of the re-rank applied to the top n_candidates windows (§4.1: the seed's direction is unstated). */
typedef enum parts_order {
    PARTS_AREA_DESC = 0, /* largest first (default) */
    PARTS_AREA_ASC = 1,  /* smallest first */
    PARTS_SCORE = 2      /* no re-rank: keep the proposer's score order */
} parts_order_t;

typedef struct parts_options {
    parts_proposer_t proposer;  /* default PARTS_EDGEBOXES */
    int n_candidates;           /* windows taken by score before the re-rank; default 100 */
    int n_keep;                 /* windows kept after the re-rank; default 20 */
    parts_order_t order;        /* default PARTS_AREA_DESC */
    int whole_image;            /* 1 (default): part 0 is the whole image */
    int min_box_area;           /* pixels; windows smaller are dropped (EdgeBoxes minBoxArea); default 1000 */
    double max_aspect_ratio;    /* max(w/h, h/w); larger windows are dropped; default 3 */
    int proposal_side;          /* the proposer runs on a copy whose longer side is at most this many pixels
                                   (area-averaged downscale; boxes scaled back to the image before the filters
                                   and the re-rank); 0 = on the image itself. Default PARTS_DEFAULT_PROPOSAL_SIDE */
    const char *bing_model_dir; /* PARTS_BING only: folder with the ObjNessB2W8* files; borrowed */
} parts_options_t;

/* Default proposal_side: EdgeBoxes on a 640 × 480 frame costs ~4× less at 320 × 240, and the chosen boxes
 * stay close to those at full scale (test_parts compares them; the eval measures the effect). */
#define PARTS_DEFAULT_PROPOSAL_SIDE 320

/* Most parts parts_propose can return for these options: n_keep + (whole_image ? 1 : 0). */
#define PARTS_DEFAULT_MAX 21

/* Fill `opt` with the defaults above. */
void parts_options_default(parts_options_t *opt);
/* Check the options (counts ≥ 1, n_keep ≤ n_candidates, ratio ≥ 1, BING folder given); detail names the field. */
pcanbnn_status_t parts_options_check(const parts_options_t *opt);
/* n_keep + (whole_image ? 1 : 0). */
int parts_max_count(const parts_options_t *opt);

/* Parts of one 8-bit BGR image (w × h pixels, rows `stride` bytes apart, stride ≥ 3w; borrowed, read only).
 * boxes receives *n_out rows of (x, y, w, h) in pixels, row-major, caller-owned with room for `capacity`
 * rows (capacity ≥ parts_max_count(opt)); scores (NULL allowed) receives one value per row: the proposer's
 * score for proposal windows (rank-based 1/(1+rank) for Selective Search and BING, whose raw values are not
 * scores), +INFINITY for the whole image. opt NULL = defaults.
 * Errors: INVALID_ARGUMENT (shapes, options), NOT_FOUND (BING model folder or files missing), BACKEND. */
pcanbnn_status_t parts_propose(const uint8_t *bgr, int w, int h, int stride, const parts_options_t *opt,
                               int32_t *boxes, float *scores, size_t capacity, int *n_out);

/* The part-set logic alone, on windows already proposed (exposed for tests and for proposers outside OpenCV):
 * cand is n_cand × 4 (x, y, w, h) in score order (best first), score n_cand values or NULL (then the order is
 * the score). Applies the size/aspect filters, top n_candidates, the re-rank, top n_keep, the whole image.
 * Same output contract as parts_propose. */
pcanbnn_status_t parts_select(const int32_t *cand, const float *score, size_t n_cand, int img_w, int img_h,
                              const parts_options_t *opt, int32_t *boxes, float *scores, size_t capacity,
                              int *n_out);

/* The proposer's name as feature files record it: `name` (e.g. "edgeboxes") when the proposer runs at full
 * resolution, "name@SIDE" when on a copy of longer side SIDE (so that features of different proposal scales are
 * not mixed). buf: size bytes. */
void parts_id(const pcanbnn_parts_t *parts, const char *name, char *buf, size_t size);

/* Parse a proposer name ("edgeboxes", "selective-search" or "ss", "bing"); INVALID_ARGUMENT for others. */
pcanbnn_status_t parts_proposer_parse(const char *name, parts_proposer_t *out);
/* Static name of a proposer ("edgeboxes", "selective-search", "bing"), as stored in feature files. */
const char *parts_proposer_name(parts_proposer_t p);

#ifdef __cplusplus
}
#endif

#endif
