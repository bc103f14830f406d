/* proposals.h — object proposal windows from OpenCV 4.6 + contrib, as C functions (docs/algorithms.md §4.3).
 *
 *  - EdgeBoxes (cv::ximgproc) on a model-free edge map: the per-channel maximum of the Sobel gradient magnitude
 *    of the image smoothed by a Gaussian (σ = CVP_EDGE_SIGMA), divided by its maximum, thinned by non-maximum
 *    suppression along the orientation map below. The structured forest edge model is not needed. EdgeBoxes
 *    runs with the header's defaults except clusterMinMag = CVP_EDGE_CLUSTER_MIN_MAG (see proposals.cpp).
 *  - Orientation map (Dollár's formula, as the SED toolbox computes it): E smoothed by a triangle filter of
 *    radius 4, second derivatives Oxx, Oxy, Oyy by Sobel, O = mod(atan(Oyy · sign(−Oxy) / (Oxx + 1e-5)), π).
 *    sign(0) is taken as +1 so that a perfectly horizontal edge (Oxy = 0 exactly) gets π/2, not 0. O is the
 *    direction of the edge normal: ≈ 0 (or π) on a vertical edge, ≈ π/2 on a horizontal one.
 *  - Selective Search, fast mode (cv::ximgproc::segmentation), on the image scaled down so that its longer side
 *    is at most CVP_SS_MAX_SIDE (its run time grows fast with size); boxes are scaled back. No scores: the
 *    output order is the ranking. OpenCV ranks with libc rand(), so each call reseeds it (srand) under a
 *    process-wide lock: the output depends on the image only, and the process's rand() stream is reset.
 *  - BING (cv::saliency::ObjectnessBING) with a user-given model folder; OpenCV silently returns no boxes for a
 *    wrong folder, so the files are checked first (PCANBNN_ERR_NOT_FOUND naming the missing one). OpenCV's
 *    BING prints timing lines on stdout; fd 1 is pointed at /dev/null during the call (under a lock).
 *
 * Images are 8-bit BGR, w × h pixels, rows `stride` bytes apart; borrowed, read only. Boxes are (x, y, w, h).
 * No exception leaves these functions. */
#ifndef PCANBNN_CV_PROPOSALS_H
#define PCANBNN_CV_PROPOSALS_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CVP_SS_MAX_SIDE 500
#define CVP_EDGE_SIGMA 1.0
#define CVP_EDGE_CLUSTER_MIN_MAG 2.0f

/* A list of proposal windows, best first. Owned by the list: free with cvp_boxes_free. */
typedef struct cvp_boxes {
    int32_t *xywh; /* n × 4 */
    float *score;  /* n values; the proposer's score (EdgeBoxes) or 1 / (1 + rank) (Selective Search, BING) */
    size_t n;
} cvp_boxes_t;

void cvp_boxes_free(cvp_boxes_t *b);

/* Edge map E (w × h floats, caller-owned) in [0, 1]: per-channel max Sobel magnitude of the smoothed image /
 * its maximum. */
pcanbnn_status_t cvp_sobel_edges(const uint8_t *bgr, int w, int h, size_t stride, float *E);
/* Orientation map O (w × h floats, caller-owned) in [0, π) of an edge map E (borrowed), formula above. */
pcanbnn_status_t cvp_orientation(const float *E, int w, int h, float *O);
/* Thin E along O: a pixel survives if 1.01 × E ≥ both neighbours at distance 1 along the normal (bilinear);
 * pixels within 5 of the border are scaled down linearly (Dollár's edgesNms with r = 1, s = 5, m = 1.01). */
pcanbnn_status_t cvp_edge_nms(const float *E, const float *O, int w, int h, float *out);

/* EdgeBoxes with the defaults of the installed header except maxBoxes, minBoxArea and maxAspectRatio. */
pcanbnn_status_t cvp_edgeboxes(const uint8_t *bgr, int w, int h, size_t stride, int max_boxes, float min_box_area,
                               float max_aspect_ratio, cvp_boxes_t *out);
/* Selective Search, fast mode (base k = 150, inc k = 150, sigma = 0.8), at most max_boxes windows. */
pcanbnn_status_t cvp_selective_search(const uint8_t *bgr, int w, int h, size_t stride, int max_boxes,
                                      cvp_boxes_t *out);
/* Check that `dir` holds the BING model (ObjNessB2W8{MAXBGR,HSV,I}.{wS1,wS2,idx}.yml.gz). */
pcanbnn_status_t cvp_bing_check(const char *dir);
/* BING windows with the model in `dir` (checked as above), in BING's order, at most max_boxes. */
pcanbnn_status_t cvp_bing(const uint8_t *bgr, int w, int h, size_t stride, const char *dir, int max_boxes,
                          cvp_boxes_t *out);

/* Area-averaged downscale (cv::resize INTER_AREA) of a BGR image to out_w × out_h (out: out_w · 3 bytes per row,
 * caller-owned). */
pcanbnn_status_t cvp_downscale(const uint8_t *bgr, int w, int h, size_t stride, uint8_t *out, int out_w, int out_h);

/* Read an image file as 8-bit BGR: *bgr (malloc'ed, stride 3 · w, caller frees). NOT_FOUND for a missing
 * file, FORMAT for one OpenCV cannot decode. */
pcanbnn_status_t cvp_read_bgr(const char *path, uint8_t **bgr, int *w, int *h);

#ifdef __cplusplus
}
#endif

#endif
