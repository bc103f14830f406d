/* dnn.cpp — OpenCV dnn side of the CNN trunk (see dnn.h). No exception leaves this file: every extern "C" body
 * runs inside dnn_guard(), which maps cv::Exception / std::bad_alloc / anything else to a status. */
#include "core/cxx_guard.hpp"
#include "cv/dnn.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "cv/image_io.h"

struct cvdnn_net {
    cv::dnn::Net net;
    std::string path; /* for messages */
};

namespace {

template <typename F> pcanbnn_status_t dnn_guard(const char *what, F &&body)
{
    return cxx_guard("OpenCV", what, std::forward<F>(body));
}

pcanbnn_status_t check_file(const char *path, const char *what)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        if (errno == ENOENT || errno == ENOTDIR)
            return err_set(PCANBNN_ERR_NOT_FOUND, "%s: no such %s file", path, what);
        return err_set(PCANBNN_ERR_IO, "%s: cannot access %s file: %s", path, what, strerror(errno));
    }
    if (!S_ISREG(st.st_mode)) return err_set(PCANBNN_ERR_IO, "%s: %s is not a regular file", path, what);
    return PCANBNN_OK;
}

/* Copy a float Mat of any dimensionality into a new blob. */
pcanbnn_status_t mat_to_blob(const cv::Mat &m, cvdnn_blob_t *out, const char *what)
{
    if (m.depth() != CV_32F || m.channels() != 1)
        return err_set(PCANBNN_ERR_UNSUPPORTED, "%s: blob is not single-channel float (type %d)", what, m.type());
    if (m.dims > CVDNN_MAX_DIMS) return err_set(PCANBNN_ERR_UNSUPPORTED, "%s: blob has %d dims", what, m.dims);
    cv::Mat c = m.isContinuous() ? m : m.clone();
    cvdnn_blob_t b;
    memset(&b, 0, sizeof b);
    b.ndims = c.dims;
    for (int i = 0; i < c.dims; i++) b.dims[i] = c.size[i];
    size_t n = c.total();
    b.data = (float *)malloc((n ? n : 1) * sizeof(float));
    if (!b.data) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: %zu floats", what, n);
    if (n) memcpy(b.data, c.ptr<float>(), n * sizeof(float));
    *out = b;
    return PCANBNN_OK;
}

/* OpenCV 4.6 names an ONNX layer "onnx_node!" + the node's name (its output's name when the node has none), so a
 * manifest's plain node name is tried with that prefix first, then as given. (The prefixed layer is the node
 * itself; a layer under the plain name can be an alias added for a graph output, without parameters.) */
pcanbnn_status_t layer_id(const cvdnn_net_t *net, const char *name, int *id, std::string *full = nullptr)
{
    std::string n = std::string("onnx_node!") + name;
    int i = net->net.getLayerId(n);
    if (i < 0) {
        n = name;
        i = net->net.getLayerId(n);
    }
    if (i < 0) return err_set(PCANBNN_ERR_NOT_FOUND, "%s: no layer named '%s'", net->path.c_str(), name);
    *id = i;
    if (full) *full = n;
    return PCANBNN_OK;
}

} // namespace

extern "C" {

size_t cvdnn_blob_count(const cvdnn_blob_t *b)
{
    if (!b || b->ndims <= 0) return 0;
    size_t n = 1;
    for (int i = 0; i < b->ndims; i++) n *= (size_t)b->dims[i];
    return n;
}

void cvdnn_blob_free(cvdnn_blob_t *b)
{
    if (!b) return;
    free(b->data);
    memset(b, 0, sizeof *b);
}

pcanbnn_status_t cvdnn_load(cvdnn_net_t **out, cvdnn_format_t format, const char *weights, const char *config)
{
    ARG_CHECK(out && weights, "cvdnn_load: out or weights is NULL");
    ARG_CHECK(format == CVDNN_ONNX || (format == CVDNN_CAFFE && config), "cvdnn_load: a Caffe model needs config");
    return dnn_guard("cvdnn_load", [&]() -> pcanbnn_status_t {
        pcanbnn_status_t st = check_file(weights, "model weights");
        if (st) return st;
        if (format == CVDNN_CAFFE && (st = check_file(config, "model config (prototxt)"))) return st;
        cvdnn_net_t *n = new cvdnn_net_t();
        n->path = weights;
        try {
            n->net = format == CVDNN_ONNX ? cv::dnn::readNetFromONNX(weights)
                                          : cv::dnn::readNetFromCaffe(config, weights);
        } catch (const cv::Exception &e) {
            delete n;
            return err_set(PCANBNN_ERR_FORMAT, "%s: OpenCV cannot load the model: %s", weights, e.what());
        }
        if (n->net.empty()) {
            delete n;
            return err_set(PCANBNN_ERR_FORMAT, "%s: OpenCV loaded an empty network", weights);
        }
        n->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
        n->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
        *out = n;
        return PCANBNN_OK;
    });
}

void cvdnn_free(cvdnn_net_t *net)
{
    try {
        delete net;
    } catch (...) {
    }
}

pcanbnn_status_t cvdnn_check_layer(const cvdnn_net_t *net, const char *name)
{
    ARG_CHECK(net && name, "cvdnn_check_layer: net or name is NULL");
    return dnn_guard("cvdnn_check_layer", [&]() -> pcanbnn_status_t {
        int id;
        return layer_id(net, name, &id);
    });
}

pcanbnn_status_t cvdnn_forward(cvdnn_net_t *net, const float *input, int n, int c, int h, int w,
                               const char *const *layers, size_t n_layers, cvdnn_blob_t *outs)
{
    ARG_CHECK(net && input && layers && outs, "cvdnn_forward: NULL argument");
    ARG_CHECK(n >= 1 && c >= 1 && h >= 1 && w >= 1, "cvdnn_forward: input shape %d×%d×%d×%d", n, c, h, w);
    ARG_CHECK(n_layers >= 1, "cvdnn_forward: no output layer");
    return dnn_guard("cvdnn_forward", [&]() -> pcanbnn_status_t {
        std::vector<cv::String> names;
        for (size_t i = 0; i < n_layers; i++) {
            int id;
            std::string full;
            pcanbnn_status_t st = layer_id(net, layers[i], &id, &full);
            if (st) return st;
            names.push_back(full);
        }
        int shape[4] = {n, c, h, w};
        /* a header over the caller's buffer: OpenCV copies the input into its own blob in setInput */
        cv::Mat blob(4, shape, CV_32F, const_cast<float *>(input));
        net->net.setInput(blob);
        std::vector<cv::Mat> res;
        net->net.forward(res, names);
        if (res.size() != n_layers)
            return err_set(PCANBNN_ERR_BACKEND, "cvdnn_forward: OpenCV returned %zu outputs for %zu layers",
                           res.size(), n_layers);
        for (size_t i = 0; i < n_layers; i++) {
            pcanbnn_status_t st = mat_to_blob(res[i], &outs[i], layers[i]);
            if (st == PCANBNN_OK && (outs[i].ndims < 1 || outs[i].dims[0] != n))
                st = err_set(PCANBNN_ERR_BACKEND, "cvdnn_forward: layer '%s' output has batch %d, expected %d",
                             layers[i], outs[i].ndims ? outs[i].dims[0] : 0, n);
            if (st) {
                for (size_t j = 0; j <= i; j++) cvdnn_blob_free(&outs[j]);
                return st;
            }
        }
        return PCANBNN_OK;
    });
}

pcanbnn_status_t cvdnn_get_param(const cvdnn_net_t *net, const char *layer, int index, cvdnn_blob_t *out)
{
    ARG_CHECK(net && layer && out && index >= 0, "cvdnn_get_param: bad argument");
    return dnn_guard("cvdnn_get_param", [&]() -> pcanbnn_status_t {
        int id;
        pcanbnn_status_t st = layer_id(net, layer, &id);
        if (st) return st;
        cv::Ptr<cv::dnn::Layer> l = net->net.getLayer(id);
        if (!l || index >= (int)l->blobs.size())
            return err_set(PCANBNN_ERR_NOT_FOUND, "%s: layer '%s' has %zu parameter blobs, no blob %d",
                           net->path.c_str(), layer, l ? l->blobs.size() : (size_t)0, index);
        char what[256];
        snprintf(what, sizeof what, "%s: layer '%s' blob %d", net->path.c_str(), layer, index);
        return mat_to_blob(l->blobs[index], out, what);
    });
}

pcanbnn_status_t cvdnn_set_param(cvdnn_net_t *net, const char *layer, int index, const float *data,
                                 const int *dims, int ndims)
{
    ARG_CHECK(net && layer && data && dims && index >= 0, "cvdnn_set_param: bad argument");
    ARG_CHECK(ndims >= 1 && ndims <= CVDNN_MAX_DIMS, "cvdnn_set_param: ndims %d", ndims);
    return dnn_guard("cvdnn_set_param", [&]() -> pcanbnn_status_t {
        int id;
        pcanbnn_status_t st = layer_id(net, layer, &id);
        if (st) return st;
        cv::Ptr<cv::dnn::Layer> l = net->net.getLayer(id);
        if (!l || index >= (int)l->blobs.size())
            return err_set(PCANBNN_ERR_NOT_FOUND, "%s: layer '%s' has no parameter blob %d", net->path.c_str(),
                           layer, index);
        const cv::Mat &cur = l->blobs[index];
        bool same = cur.dims == ndims;
        for (int i = 0; same && i < ndims; i++) same = cur.size[i] == dims[i];
        if (!same)
            return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "cvdnn_set_param: layer '%s' blob %d: shape differs",
                           layer, index);
        /* Written in place rather than through Net::setParam: some layers keep their own header on the blob's
         * memory from construction (InnerProduct's weightsMat), and would not see a replaced Mat. */
        if (cur.depth() != CV_32F || !cur.isContinuous())
            return err_set(PCANBNN_ERR_UNSUPPORTED, "cvdnn_set_param: layer '%s' blob %d is not a dense float blob",
                           layer, index);
        memcpy(const_cast<uchar *>(cur.data), data, cur.total() * sizeof(float));
        return PCANBNN_OK;
    });
}

pcanbnn_status_t cv_image_read(const char *path, cv_image_t *out)
{
    ARG_CHECK(path && out, "cv_image_read: path or out is NULL");
    return dnn_guard("cv_image_read", [&]() -> pcanbnn_status_t {
        cv::Mat img;
        uint8_t *data = NULL;
        pcanbnn_status_t st = cvio_decode(path, 3, img);
        if (!st) st = cvio_copy_pixels(img, path, &data);
        if (st) return st;
        out->data = data;
        out->width = img.cols;
        out->height = img.rows;
        out->stride = (size_t)img.cols * 3;
        return PCANBNN_OK;
    });
}

void cv_image_free(cv_image_t *img)
{
    if (!img) return;
    free(img->data);
    memset(img, 0, sizeof *img);
}

pcanbnn_status_t cv_crop_warp(const uint8_t *bgr, int width, int height, size_t stride, const int32_t box[4],
                              int out_w, int out_h, uint8_t *out)
{
    ARG_CHECK(bgr && box && out, "cv_crop_warp: NULL argument");
    ARG_CHECK(width >= 1 && height >= 1 && stride >= (size_t)width * 3, "cv_crop_warp: image %d×%d, stride %zu",
              width, height, stride);
    ARG_CHECK(out_w >= 1 && out_h >= 1, "cv_crop_warp: output %d×%d", out_w, out_h);
    int x0 = box[0] < 0 ? 0 : box[0], y0 = box[1] < 0 ? 0 : box[1];
    long x1 = (long)box[0] + box[2], y1 = (long)box[1] + box[3];
    if (x1 > width) x1 = width;
    if (y1 > height) y1 = height;
    ARG_CHECK(x1 > x0 && y1 > y0, "cv_crop_warp: box (%d, %d, %d, %d) is empty inside the %d×%d image", box[0],
              box[1], box[2], box[3], width, height);
    return dnn_guard("cv_crop_warp", [&]() -> pcanbnn_status_t {
        cv::Mat img(height, width, CV_8UC3, const_cast<uint8_t *>(bgr), stride);
        cv::Mat roi = img(cv::Rect(x0, y0, (int)(x1 - x0), (int)(y1 - y0)));
        cv::Mat dst(out_h, out_w, CV_8UC3, out);
        cv::resize(roi, dst, cv::Size(out_w, out_h), 0, 0, cv::INTER_LINEAR);
        if (dst.data != out) return err_set(PCANBNN_ERR_INTERNAL, "cv_crop_warp: resize reallocated");
        return PCANBNN_OK;
    });
}

pcanbnn_status_t cvdnn_head_create(cvdnn_net_t **out, int conv1x1, const float *weights, const float *bias, int n_out,
                                   int k_in, int activation)
{
    ARG_CHECK(out && weights && n_out >= 1 && k_in >= 1, "cvdnn_head_create: bad argument");
    *out = nullptr;
    return dnn_guard("cvdnn_head_create", [&]() -> pcanbnn_status_t {
        cvdnn_net_t *n = new cvdnn_net_t();
        n->path = "(head-only network)";
        cv::dnn::LayerParams lp;
        lp.name = "head";
        if (conv1x1) {
            lp.type = "Convolution";
            lp.set("kernel_size", 1);
            lp.set("num_output", n_out);
            lp.set("bias_term", bias != nullptr);
            int wd[4] = {n_out, k_in, 1, 1};
            lp.blobs.push_back(cv::Mat(4, wd, CV_32F, const_cast<float *>(weights)).clone());
        } else {
            lp.type = "InnerProduct";
            lp.set("num_output", n_out);
            lp.set("bias_term", bias != nullptr);
            lp.set("axis", 1);
            lp.blobs.push_back(cv::Mat(n_out, k_in, CV_32F, const_cast<float *>(weights)).clone());
        }
        if (bias) lp.blobs.push_back(cv::Mat(1, n_out, CV_32F, const_cast<float *>(bias)).clone());
        n->net.addLayerToPrev(lp.name, lp.type, lp);
        if (activation != 0) {
            cv::dnn::LayerParams ap;
            ap.name = "act";
            if (activation == 2) {
                ap.type = "ReLU6";
                ap.set("min_value", 0.0f);
                ap.set("max_value", 6.0f);
            } else {
                ap.type = "ReLU";
            }
            n->net.addLayerToPrev(ap.name, ap.type, ap);
        }
        if (conv1x1) {
            cv::dnn::LayerParams pp;
            pp.name = "pool";
            pp.type = "Pooling";
            pp.set("pool", "ave");
            pp.set("global_pooling", true);
            n->net.addLayerToPrev(pp.name, pp.type, pp);
        }
        n->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
        n->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
        *out = n;
        return PCANBNN_OK;
    });
}

pcanbnn_status_t cvdnn_first_bad_layer(const cvdnn_net_t *net, int n, int c, int h, int w, char *name,
                                       size_t name_size, char *type, size_t type_size)
{
    ARG_CHECK(net && name && type && name_size && type_size, "cvdnn_first_bad_layer: NULL argument");
    name[0] = type[0] = '\0';
    return dnn_guard("cvdnn_first_bad_layer", [&]() -> pcanbnn_status_t {
        /* OpenCV logs every failed shape inference on stderr; the library never prints */
        const cv::utils::logging::LogLevel old =
            cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
        const cv::dnn::MatShape shape = {n, c, h, w};
        std::vector<cv::String> names = net->net.getLayerNames();
        for (const cv::String &ln : names) {
            const int id = net->net.getLayerId(ln);
            std::vector<cv::dnn::MatShape> in, outs;
            try {
                net->net.getLayerShapes(shape, id, in, outs);
            } catch (...) {
                std::string shown = ln.rfind("onnx_node!", 0) == 0 ? ln.substr(10) : std::string(ln);
                std::snprintf(name, name_size, "%s", shown.c_str());
                cv::Ptr<cv::dnn::Layer> layer = net->net.getLayer(id);
                std::snprintf(type, type_size, "%s", layer ? layer->type.c_str() : "?");
                break;
            }
        }
        cv::utils::logging::setLogLevel(old);
        return PCANBNN_OK;
    });
}

pcanbnn_status_t cvdnn_layer_shape(const cvdnn_net_t *net, const char *layer, int n, int c, int h, int w,
                                   int *dims, int *ndims)
{
    ARG_CHECK(net && layer && dims && ndims, "cvdnn_layer_shape: NULL argument");
    return dnn_guard("cvdnn_layer_shape", [&]() -> pcanbnn_status_t {
        int id;
        pcanbnn_status_t st = layer_id(net, layer, &id);
        if (st) return st;
        std::vector<cv::dnn::MatShape> in, outs;
        cv::dnn::MatShape shape = {n, c, h, w};
        net->net.getLayerShapes(shape, id, in, outs);
        if (outs.empty() || outs[0].size() > CVDNN_MAX_DIMS)
            return err_set(PCANBNN_ERR_BACKEND, "%s: no output shape for layer '%s'", net->path.c_str(), layer);
        *ndims = (int)outs[0].size();
        for (int i = 0; i < *ndims; i++) dims[i] = outs[0][i];
        return PCANBNN_OK;
    });
}

} // extern "C"
