/* cnn.h — a CNN feature model: OpenCV dnn trunk + the dense stage on our kernel (internal side of
 * pcanbnn_model_t).
 *
 * Per part (a box of an image): crop, warp anisotropically to the network input (bilinear), reorder channels,
 * x' = (x − mean) · scale, CHW float (cnn_crops); run OpenCV up to the trunk layer (cnn_trunk), which also lays the
 * trunk output out as the dense stage's rows; then the dense stage (cnn_dense):
 *   fc      (AlexNet pool5 → fc6): the C·H·W trunk output flattened is one row of K = C·H·W, Y = act(x·Wᵀ + b);
 *   conv1x1 (EfficientNet-Lite0 head): each of the H·W positions is one row of K = C channels, and the part's
 *           descriptor is the mean over positions of act(x·Wᵀ + b) — dense_forward with pool = H·W.
 * W and b are the model's own (Net::getParam of the dense layer), so the descriptor equals OpenCV's forward of the
 * same layer (test_cnn checks it).
 *
 * Threading: a model serialises its own calls (OpenCV's Net is not reentrant); cnn_crops is reentrant. */
#ifndef PCANBNN_CNN_H
#define PCANBNN_CNN_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "cnn/manifest.h"
#include "cv/dnn.h"
#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Crops per OpenCV forward: bounds the input blob (32 × 3 × 224 × 224 floats = 19 MB). */
#define CNN_TRUNK_CHUNK 32

struct pcanbnn_model {
    pcanbnn_context_t *ctx; /* borrowed */
    cnn_manifest_t man;
    cvdnn_net_t *net;       /* owned */
    pcanbnn_dense_t *dense; /* owned */
    size_t dim;             /* N: descriptor length */
    size_t K;               /* dense row length */
    size_t rows;            /* dense rows per part (H·W for conv1x1, 1 for fc) */
    int trunk_c, trunk_h, trunk_w; /* trunk output per part (fc: trunk_c = K, h = w = 1 when flat) */
    pthread_mutex_t lock;
};

/* Preprocess one warped crop: bgr is m->input_height × input_width × 3 bytes (BGR); out receives 3 planes of
 * input_height × input_width floats in the network's channel order, (x − mean[c]) · scale[c]. */
void cnn_preprocess(const cnn_manifest_t *m, const uint8_t *bgr, float *out);

/* Crops of n boxes (n × 4: x, y, w, h) of one BGR image into out (n × 3 × H × W floats, caller-owned).
 * scratch: H × W × 3 bytes, caller-owned. Reentrant. */
pcanbnn_status_t cnn_crops(const cnn_manifest_t *m, const uint8_t *bgr, int width, int height, size_t stride,
                           const int32_t *boxes, size_t n, float *out, uint8_t *scratch);

/* Trunk on n preprocessed crops (n × 3 × H × W, borrowed); rows receives n × model->rows × model->K floats
 * (caller-owned): for conv1x1 the trunk's C × (H·W) output per part transposed to (H·W) × C. */
pcanbnn_status_t cnn_trunk(pcanbnn_model_t *model, const float *input, size_t n, float *rows);

/* Dense stage on the rows of n parts (n × rows × K, borrowed): desc receives n × dim (caller-owned). */
pcanbnn_status_t cnn_dense(pcanbnn_model_t *model, const float *rows, size_t n, float *desc);

/* Build the model from a parsed manifest (no name lookup). */
pcanbnn_status_t cnn_model_create(pcanbnn_model_t **out, pcanbnn_context_t *ctx, const cnn_manifest_t *man);
/* The OpenCV network (borrowed), for tests that replace weights (cvdnn_set_param) before the first forward;
 * call cnn_model_reload_dense afterwards so the dense stage uses the new weights. */
cvdnn_net_t *cnn_model_net(pcanbnn_model_t *model);
pcanbnn_status_t cnn_model_reload_dense(pcanbnn_model_t *model);

#ifdef __cplusplus
}
#endif

#endif
