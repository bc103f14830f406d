/* sift.h — OpenCV adapter for the overlap pipeline: SIFT keypoints + descriptors, putative matches by the
 * ratio test, RANSAC fundamental-matrix verification, and a side-by-side drawing of kept/rejected matches.
 * C interface over C++ (sift.cpp); every function catches all exceptions and maps them to a status. */
#ifndef PCANBNN_CV_SIFT_H
#define PCANBNN_CV_SIFT_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Keypoints of one image. Owned by whoever filled it; release with cvsift_free. */
typedef struct cv_keypoints {
    size_t n;
    float *xy;   /* n × 2 pixels (x = column, y = row), malloc'ed */
    float *desc; /* n × 128 SIFT descriptor values, malloc'ed */
} cv_keypoints_t;

/* Detect SIFT keypoints (OpenCV defaults: 3 layers per octave, contrast 0.04, edge 10, σ 1.6) in the image at
 * image_path, read as grey. max_keypoints > 0 keeps the strongest that many (OpenCV's nfeatures); 0 = no cap.
 * An image without keypoints is not an error (out->n = 0, NULL arrays). A missing file → PCANBNN_ERR_NOT_FOUND,
 * an unreadable one → PCANBNN_ERR_IO, both naming the path. On failure *out is left untouched. */
pcanbnn_status_t cvsift_detect(const char *image_path, int max_keypoints /* 0 = no cap */, cv_keypoints_t *out);

/* OpenCV's default contrast threshold (on the difference of Gaussians, image values in [0, 1], before OpenCV
 * divides it by the 3 layers per octave). */
#define CVSIFT_CONTRAST_OPENCV 0.04

/* cvsift_detect with a contrast threshold of its own (0 < contrast ≤ 1): lower keeps weaker extrema, so more
 * keypoints in low-contrast texture. cvsift_detect is this with CVSIFT_CONTRAST_OPENCV. */
pcanbnn_status_t cvsift_detect_contrast(const char *image_path, int max_keypoints, double contrast,
                                        cv_keypoints_t *out);

/* The same on an 8-bit grey image already in memory (rows × cols, row stride `stride` bytes; borrowed). */
pcanbnn_status_t cvsift_detect_gray(const uint8_t *pixels, int rows, int cols, size_t stride, int max_keypoints,
                                    cv_keypoints_t *out);

/* Free the arrays of k and zero it; NULL or an empty k is a no-op. */
void cvsift_free(cv_keypoints_t *k);

/* Putative matches by the ratio test on squared distances (vl_ubcmatch semantics): for each keypoint ia of a,
 * with d1 and d2 the smallest and second-smallest squared Euclidean descriptor distances to b, keep (ia, ib1)
 * if ratio·d1² < d2² (d2 = +∞ when b has one keypoint). ratio 1.5 is the VFC demo's default; ratio ≥ 1.
 * *pairs receives n × 2 uint32 (ia, ib), malloc'ed (NULL when *n = 0), ordered by ia; caller frees. */
pcanbnn_status_t cvsift_match(const cv_keypoints_t *a, const cv_keypoints_t *b, double ratio,
                              uint32_t **pairs /* n×2 (ia, ib), malloc'ed */, size_t *n);

/* The same with a one-to-one rule on top of the ratio test (mode = pcanbnn_matching_t):
 *   PCANBNN_MATCHING_RATIO   the ratio test alone (cvsift_match): many a-keypoints may share one b-keypoint;
 *   PCANBNN_MATCHING_UNIQUE  of the ratio-test matches that share a keypoint of b, only the one with the smallest
 *                            distance stays (ties: the lower ia), so every keypoint of either image is in at most
 *                            one match;
 *   PCANBNN_MATCHING_MUTUAL  a ratio-test match (ia, ib) stays only if ia is also ib's nearest neighbour in a
 *                            — mutual nearest neighbours, one-to-one as well.
 * Same output conventions as cvsift_match. */
pcanbnn_status_t cvsift_match_mode(const cv_keypoints_t *a, const cv_keypoints_t *b, double ratio, int mode,
                                   uint32_t **pairs /* n×2 (ia, ib), malloc'ed */, size_t *n);

/* RANSAC verification with OpenCV's fundamental-matrix estimator (FM_RANSAC): x1, x2 are n × 2 pixel
 * coordinates (borrowed), threshold is the max epipolar distance in pixels, confidence in (0, 1).
 * mask (n bytes, caller-owned) receives 1 for inliers, 0 otherwise; *n_inliers their count.
 * n < 8 is not an error: every mask entry 0, *n_inliers = 0. */
pcanbnn_status_t cvsift_ransac_fundamental(const double *x1, const double *x2, size_t n, double threshold,
                                           double confidence, uint8_t *mask, size_t *n_inliers);

/* Draw the two images side by side (b to the right of a) with a line per match: green for kept[i] != 0,
 * red (thin) for rejected; writes a PNG atomically to out_png. x1, x2: n × 2 pixels; kept: n bytes or NULL
 * (all kept). All borrowed. */
pcanbnn_status_t cvsift_draw_matches(const char *image_a, const char *image_b, const double *x1, const double *x2,
                                     const uint8_t *kept, size_t n, const char *out_png);

#ifdef __cplusplus
}
#endif

#endif
