/* dnn.h — OpenCV dnn adapter for the CNN trunk (internal): load an ONNX or Caffe network, forward a batch of
 * preprocessed crops to named layers, read and replace a layer's weights; plus the image side of the pipeline
 * (read an image file as BGR, crop a box and warp it to the network's input size).
 * C interface over C++ (dnn.cpp): every function catches all exceptions and maps them to a status
 * (PCANBNN_ERR_BACKEND with OpenCV's message, PCANBNN_ERR_OUT_OF_MEMORY for std::bad_alloc).
 *
 * Threading: a cvdnn_net_t is not thread-safe (OpenCV's Net keeps its blobs inside); use one per thread or
 * serialise. The image functions are reentrant. OpenCV runs each forward on its own thread pool. */
#ifndef PCANBNN_CV_DNN_H
#define PCANBNN_CV_DNN_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CVDNN_MAX_DIMS 6

/* A float blob: dims[0 .. ndims) (row-major, dims[0] is the batch for activations), data owned (malloc) by
 * whoever received it; release with cvdnn_blob_free. */
typedef struct cvdnn_blob {
    float *data;
    int ndims;
    int dims[CVDNN_MAX_DIMS];
} cvdnn_blob_t;

/* Number of floats in a blob (product of its dims; 0 for an empty blob). */
size_t cvdnn_blob_count(const cvdnn_blob_t *b);
/* Free b->data and zero *b; NULL-safe. */
void cvdnn_blob_free(cvdnn_blob_t *b);

typedef struct cvdnn_net cvdnn_net_t;

typedef enum cvdnn_format {
    CVDNN_ONNX = 0,  /* weights = .onnx file, config unused */
    CVDNN_CAFFE = 1  /* weights = .caffemodel, config = deploy .prototxt */
} cvdnn_format_t;

/* Load a network on OpenCV's CPU backend (DNN_BACKEND_OPENCV, DNN_TARGET_CPU). A missing file is
 * PCANBNN_ERR_NOT_FOUND naming the path; a file OpenCV cannot parse is PCANBNN_ERR_FORMAT with its message.
 * The caller owns *out (cvdnn_free). */
pcanbnn_status_t cvdnn_load(cvdnn_net_t **out, cvdnn_format_t format, const char *weights, const char *config);
void cvdnn_free(cvdnn_net_t *net);

/* PCANBNN_OK when the network has a layer called `name`, else PCANBNN_ERR_NOT_FOUND naming it (and the file). */
pcanbnn_status_t cvdnn_check_layer(const cvdnn_net_t *net, const char *name);

/* Output shape of `layer` for an n × c × h × w input, without running the network (OpenCV's shape inference):
 * dims[0 .. *ndims), dims has room for CVDNN_MAX_DIMS. */
pcanbnn_status_t cvdnn_layer_shape(const cvdnn_net_t *net, const char *layer, int n, int c, int h, int w,
                                   int *dims, int *ndims);

/* A head-only network built in OpenCV (for benchmarks: OpenCV's own cost of the dense stage, fed the trunk's
 * output blob): conv1x1 = 1 → Convolution 1×1 (weights n_out × k_in) + activation + global average pooling, input
 * n × k_in × H × W; conv1x1 = 0 → InnerProduct (n_out × k_in) + activation on n × k_in. activation: 0 none,
 * 1 ReLU, 2 ReLU6 (pcanbnn_activation_t's values). bias may be NULL. The output layer is the last one: "pool",
 * "act" or "head". Weights are copied. */
pcanbnn_status_t cvdnn_head_create(cvdnn_net_t **out, int conv1x1, const float *weights, const float *bias, int n_out,
                                   int k_in, int activation);

/* The first layer (in the network's order) whose output shape cannot be inferred for an n × c × h × w input:
 * its name (without OpenCV's "onnx_node!" prefix) and type into name/type; both "" when every layer works.
 * OpenCV's log is silenced while it tries. */
pcanbnn_status_t cvdnn_first_bad_layer(const cvdnn_net_t *net, int n, int c, int h, int w, char *name,
                                       size_t name_size, char *type, size_t type_size);

/* Forward n images (input: n × c × h × w floats, NCHW, borrowed) and collect the outputs of the layers named in
 * layers[0 .. n_layers) into outs[0 .. n_layers) (each a new blob, dims[0] = n; the caller frees them).
 * On failure no blob is left allocated. */
pcanbnn_status_t cvdnn_forward(cvdnn_net_t *net, const float *input, int n, int c, int h, int w,
                               const char *const *layers, size_t n_layers, cvdnn_blob_t *outs);

/* Copy parameter blob `index` of layer `layer` (0 = weights, 1 = bias for Convolution and InnerProduct) into *out
 * (a new blob). PCANBNN_ERR_NOT_FOUND when the layer has no such blob. */
pcanbnn_status_t cvdnn_get_param(const cvdnn_net_t *net, const char *layer, int index, cvdnn_blob_t *out);
/* Overwrite parameter blob `index` of `layer` with `data` (dims[0 .. ndims), copied in place). The shape must equal the
 * current blob's (PCANBNN_ERR_INVALID_ARGUMENT otherwise). Set parameters before the first forward: OpenCV
 * fuses layers at the first forward and later changes may not reach the fused weights. */
pcanbnn_status_t cvdnn_set_param(cvdnn_net_t *net, const char *layer, int index, const float *data,
                                 const int *dims, int ndims);

/* ---- images ---- */

/* An 8-bit BGR image, rows `stride` bytes apart; data owned (malloc) by whoever received it. */
typedef struct cv_image {
    uint8_t *data;
    int width, height;
    size_t stride;
} cv_image_t;

/* Read an image file (any format OpenCV decodes; grey and alpha converted to BGR). Missing file:
 * PCANBNN_ERR_NOT_FOUND; undecodable: PCANBNN_ERR_FORMAT; both name the path. */
pcanbnn_status_t cv_image_read(const char *path, cv_image_t *out);
void cv_image_free(cv_image_t *img);

/* Crop box (x, y, w, h; clipped to the image, must keep ≥ 1 pixel) out of a BGR image (borrowed) and warp it
 * anisotropically to out_w × out_h with bilinear interpolation (cv::resize INTER_LINEAR, the interpolation of
 * cv::dnn::blobFromImage). out: out_h × out_w × 3 bytes, BGR, caller-owned. */
pcanbnn_status_t cv_crop_warp(const uint8_t *bgr, int width, int height, size_t stride, const int32_t box[4],
                              int out_w, int out_h, uint8_t *out);

#ifdef __cplusplus
}
#endif

#endif
