/* extract.h — the feature extraction pipeline (internal side of pcanbnn_extract_features).
 *
 * For each image: decode (BGR), parts (a box source: the proposer, or the whole image), crops warped to the
 * model input, trunk, dense stage, one descriptor per part; all collected into a feature set and written as one
 * feature file (featfile_write).
 *
 * Batching: images are taken EXTRACT_BATCH_IMAGES at a time; their decoding, proposals and crops run in parallel
 * (OpenMP, ctx_threads threads), then the trunk runs over all their crops (OpenCV, in chunks) and their rows
 * accumulate until at least EXTRACT_DENSE_PARTS parts are waiting, when one dense call runs over all of them:
 * the dense kernel sees the parts of many images at once.
 *
 * A failing image (unreadable, undecodable, no parts, a proposer error) is reported through log_msg(WARN) with
 * its path and skipped; everything else continues. */
#ifndef PCANBNN_EXTRACT_H
#define PCANBNN_EXTRACT_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EXTRACT_BATCH_IMAGES 8   /* images decoded/proposed/cropped together (8 × 21 crops of 224² ≈ 100 MB) */
#define EXTRACT_DENSE_PARTS 256  /* parts gathered before one dense call */
#define EXTRACT_MAX_PARTS 64     /* most boxes a box source may return per image */

/* A box source: boxes (room for `capacity` rows of x, y, w, h) of one BGR image; *count rows written.
 * Must be callable from several threads at once. */
typedef pcanbnn_status_t (*extract_boxes_fn)(void *user, const uint8_t *bgr, int width, int height,
                                             size_t stride, int32_t *boxes, size_t capacity, size_t *count);

/* The whole image as the only box (the source used when no proposer is given). */
pcanbnn_status_t extract_whole_image(void *user, const uint8_t *bgr, int width, int height, size_t stride,
                                     int32_t *boxes, size_t capacity, size_t *count);

/* The pipeline with an explicit box source; `proposer` is the name stored in the file. Same contract as
 * pcanbnn_extract_features otherwise. */
pcanbnn_status_t extract_run(pcanbnn_model_t *model, extract_boxes_fn boxes_fn, void *boxes_user,
                             const char *proposer, const char *const *images, size_t n_images,
                             const char *out_path, pcanbnn_progress_fn progress, void *progress_user,
                             pcanbnn_extract_summary_t *summary);

#ifdef __cplusplus
}
#endif

#endif
