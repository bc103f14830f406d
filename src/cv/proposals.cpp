/* proposals.cpp — OpenCV side of the part proposers (see proposals.h). No exception leaves this file: every
 * extern "C" body runs inside cvp_guard(), which maps cv::Exception / std::bad_alloc / anything else to a
 * status. */
#include "core/cxx_guard.hpp"
#include "cv/proposals.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <mutex>
#include <new>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/saliency.hpp>
#include <opencv2/ximgproc/edgeboxes.hpp>
#include <opencv2/ximgproc/segmentation.hpp>

#include "core/error.h"
#include "cv/image_io.h"

#define CVP_SS_SEED 1u /* libc's default seed: the order a fresh process gets */

namespace {

std::mutex rand_lock;   /* libc rand() state, used by Selective Search */
std::mutex stdout_lock; /* fd 1 while BING runs, see run_quietly() */

/* OpenCV's ObjectnessBING prints timing lines with printf. The library never prints, so fd 1 points at
 * /dev/null for the duration of the call (buffers flushed before and after, so nothing leaks out later). */
template <typename F> void run_quietly(F &&body)
{
    std::lock_guard<std::mutex> lock(stdout_lock);
    std::fflush(stdout);
    std::cout.flush();
    int saved = dup(1), null = open("/dev/null", O_WRONLY | O_CLOEXEC);
    bool redirected = saved >= 0 && null >= 0 && dup2(null, 1) >= 0;
    if (null >= 0) close(null);
    try {
        body();
    } catch (...) {
        std::fflush(stdout);
        std::cout.flush();
        if (redirected) dup2(saved, 1);
        if (saved >= 0) close(saved);
        throw;
    }
    std::fflush(stdout);
    std::cout.flush();
    if (redirected) dup2(saved, 1);
    if (saved >= 0) close(saved);
}

template <typename F> pcanbnn_status_t cvp_guard(const char *what, F &&body)
{
    return cxx_guard("OpenCV", what, std::forward<F>(body));
}

pcanbnn_status_t check_image(const char *what, const uint8_t *bgr, int w, int h, size_t stride)
{
    if (!bgr) return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s: image is NULL", what);
    if (w < 1 || h < 1) return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s: image size %d x %d", what, w, h);
    if (stride < (size_t)w * 3)
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s: stride %zu < 3 x width %d", what, stride, w);
    return PCANBNN_OK;
}

/* A read-only view of the caller's BGR buffer (OpenCV needs a non-const pointer; nothing writes through it). */
cv::Mat view_bgr(const uint8_t *bgr, int w, int h, size_t stride)
{
    return cv::Mat(h, w, CV_8UC3, const_cast<uint8_t *>(bgr), stride);
}

cv::Mat sobel_edges(const cv::Mat &img)
{
    /* a light Gaussian first: raw Sobel answers every pixel of noise and texture, and EdgeBoxes' run time
     * grows with the number of small edge groups (measured on opencv-doc's baboon.jpg, 512 × 512: 20 s
     * without, 8 s with σ = 1, before the cluster threshold below) */
    cv::Mat smooth;
    cv::GaussianBlur(img, smooth, cv::Size(0, 0), CVP_EDGE_SIGMA, CVP_EDGE_SIGMA, cv::BORDER_REFLECT);
    std::vector<cv::Mat> ch;
    cv::split(smooth, ch);
    cv::Mat E = cv::Mat::zeros(img.size(), CV_32F);
    for (const cv::Mat &c : ch) {
        cv::Mat dx, dy, mag;
        cv::Sobel(c, dx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT);
        cv::Sobel(c, dy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT);
        cv::magnitude(dx, dy, mag);
        E = cv::max(E, mag);
    }
    double mx = 0;
    cv::minMaxLoc(E, nullptr, &mx);
    if (mx > 0) E = cv::min(E * (1.0 / mx), 1.0); /* the reciprocal may round a hair above 1 */
    return E;
}

cv::Mat orientation(const cv::Mat &E)
{
    /* triangle filter of radius 4: w_i = (i + 1) / (r + 1)², i = 0..r..0 */
    const int r = 4;
    cv::Mat k(1, 2 * r + 1, CV_32F);
    for (int i = 0; i <= 2 * r; i++) k.at<float>(0, i) = (float)(std::min(i, 2 * r - i) + 1) / (float)((r + 1) * (r + 1));
    cv::Mat Es, Ox, Oy, Oxx, Oxy, Oyy;
    cv::sepFilter2D(E, Es, CV_32F, k, k, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
    cv::Sobel(Es, Ox, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT);
    cv::Sobel(Es, Oy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT);
    cv::Sobel(Ox, Oxx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT);
    cv::Sobel(Oy, Oxy, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT);
    cv::Sobel(Oy, Oyy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT);
    cv::Mat O(E.size(), CV_32F);
    const float pi = (float)M_PI;
    for (int y = 0; y < E.rows; y++) {
        const float *xx = Oxx.ptr<float>(y), *xy = Oxy.ptr<float>(y), *yy = Oyy.ptr<float>(y);
        float *o = O.ptr<float>(y);
        for (int x = 0; x < E.cols; x++) {
            float sgn = -xy[x] < 0 ? -1.0f : 1.0f; /* sign(−Oxy), with sign(0) = +1 */
            float a = std::atan(yy[x] * sgn / (xx[x] + 1e-5f));
            a = std::fmod(a, pi);
            if (a < 0) a += pi;
            if (a >= pi) a -= pi;
            o[x] = a;
        }
    }
    return O;
}

float interp(const cv::Mat &E, float x, float y)
{
    const int w = E.cols, h = E.rows;
    x = std::min(std::max(x, 0.0f), (float)w - 1.001f);
    y = std::min(std::max(y, 0.0f), (float)h - 1.001f);
    int x0 = (int)x, y0 = (int)y;
    int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    float dx = x - (float)x0, dy = y - (float)y0;
    return E.at<float>(y0, x0) * (1 - dx) * (1 - dy) + E.at<float>(y0, x1) * dx * (1 - dy) +
           E.at<float>(y1, x0) * (1 - dx) * dy + E.at<float>(y1, x1) * dx * dy;
}

cv::Mat edge_nms(const cv::Mat &E, const cv::Mat &O)
{
    const int r = 1, s = 5;
    const float m = 1.01f;
    cv::Mat out = E.clone();
    for (int y = 0; y < E.rows; y++)
        for (int x = 0; x < E.cols; x++) {
            float e = E.at<float>(y, x);
            if (e == 0) continue;
            float o = O.at<float>(y, x), c = std::cos(o), sn = std::sin(o);
            e *= m;
            bool keep = true;
            for (int d = -r; d <= r && keep; d++) {
                if (d == 0) continue;
                if (e < interp(E, (float)x + (float)d * c, (float)y + (float)d * sn)) keep = false;
            }
            if (!keep) out.at<float>(y, x) = 0;
        }
    /* fade out the border, where the derivatives see the image edge */
    const int ss = std::min(s, std::min(E.cols, E.rows) / 2);
    for (int y = 0; y < E.rows; y++)
        for (int x = 0; x < E.cols; x++) {
            int dist = std::min(std::min(x, E.cols - 1 - x), std::min(y, E.rows - 1 - y));
            if (dist < ss) out.at<float>(y, x) *= (float)dist / (float)ss;
        }
    return out;
}

pcanbnn_status_t alloc_boxes(cvp_boxes_t *out, size_t n)
{
    out->xywh = (int32_t *)std::malloc((n ? n : 1) * 4 * sizeof(int32_t));
    out->score = (float *)std::malloc((n ? n : 1) * sizeof(float));
    out->n = 0;
    if (!out->xywh || !out->score) {
        cvp_boxes_free(out);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "proposals: out of memory for %zu boxes", n);
    }
    return PCANBNN_OK;
}

bool is_file(const std::string &p)
{
    struct stat st;
    return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

} // namespace

extern "C" void cvp_boxes_free(cvp_boxes_t *b)
{
    if (!b) return;
    std::free(b->xywh);
    std::free(b->score);
    b->xywh = nullptr;
    b->score = nullptr;
    b->n = 0;
}

extern "C" pcanbnn_status_t cvp_downscale(const uint8_t *bgr, int w, int h, size_t stride, uint8_t *out, int out_w,
                                          int out_h)
{
    pcanbnn_status_t st = check_image("downscale", bgr, w, h, stride);
    if (st) return st;
    ARG_CHECK(out && out_w >= 1 && out_h >= 1, "downscale: NULL output or size %d x %d", out_w, out_h);
    return cvp_guard("downscale", [&]() -> pcanbnn_status_t {
        cv::Mat dst(out_h, out_w, CV_8UC3, out, (size_t)out_w * 3);
        cv::resize(view_bgr(bgr, w, h, stride), dst, dst.size(), 0, 0, cv::INTER_AREA);
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_sobel_edges(const uint8_t *bgr, int w, int h, size_t stride, float *E)
{
    pcanbnn_status_t st = check_image("cvp_sobel_edges", bgr, w, h, stride);
    if (st) return st;
    ARG_CHECK(E, "cvp_sobel_edges: E is NULL");
    return cvp_guard("sobel edges", [&]() -> pcanbnn_status_t {
        cv::Mat e = sobel_edges(view_bgr(bgr, w, h, stride));
        for (int y = 0; y < h; y++) std::memcpy(E + (size_t)y * w, e.ptr<float>(y), (size_t)w * sizeof(float));
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_orientation(const float *E, int w, int h, float *O)
{
    ARG_CHECK(E && O && w >= 1 && h >= 1, "cvp_orientation: NULL map or size %d x %d", w, h);
    return cvp_guard("orientation map", [&]() -> pcanbnn_status_t {
        cv::Mat e(h, w, CV_32F, const_cast<float *>(E));
        cv::Mat o = orientation(e);
        for (int y = 0; y < h; y++) std::memcpy(O + (size_t)y * w, o.ptr<float>(y), (size_t)w * sizeof(float));
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_edge_nms(const float *E, const float *O, int w, int h, float *out)
{
    ARG_CHECK(E && O && out && w >= 1 && h >= 1, "cvp_edge_nms: NULL map or size %d x %d", w, h);
    return cvp_guard("edge nms", [&]() -> pcanbnn_status_t {
        cv::Mat e(h, w, CV_32F, const_cast<float *>(E)), o(h, w, CV_32F, const_cast<float *>(O));
        cv::Mat r = edge_nms(e, o);
        for (int y = 0; y < h; y++) std::memcpy(out + (size_t)y * w, r.ptr<float>(y), (size_t)w * sizeof(float));
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_edgeboxes(const uint8_t *bgr, int w, int h, size_t stride, int max_boxes,
                                          float min_box_area, float max_aspect_ratio, cvp_boxes_t *out)
{
    pcanbnn_status_t st = check_image("edgeboxes", bgr, w, h, stride);
    if (st) return st;
    ARG_CHECK(out && max_boxes >= 1, "edgeboxes: NULL output or max_boxes < 1");
    ARG_CHECK(max_aspect_ratio >= 1.0f, "edgeboxes: max aspect ratio %g < 1", (double)max_aspect_ratio);
    return cvp_guard("edgeboxes", [&]() -> pcanbnn_status_t {
        cv::Mat img = view_bgr(bgr, w, h, stride);
        cv::Mat E = sobel_edges(img);
        cv::Mat O = orientation(E);
        cv::Mat En = edge_nms(E, O);
        /* defaults of the installed edgeboxes.hpp, except the three knobs the part set controls and
         * clusterMinMag: the defaults suit structured-forest edges, which are already free of texture; on
         * Sobel edges, dropping edge groups of total magnitude < CVP_EDGE_CLUSTER_MIN_MAG removes the noise
         * groups that make EdgeBoxes slow (baboon.jpg: 8 s → 1.5 s; the three-rectangle oracle unchanged) */
        cv::Ptr<cv::ximgproc::EdgeBoxes> eb =
            cv::ximgproc::createEdgeBoxes(0.65f, 0.75f, 1.0f, 0.01f, max_boxes, 0.1f, 0.5f, CVP_EDGE_CLUSTER_MIN_MAG,
                                          max_aspect_ratio, min_box_area, 2.0f, 1.5f);
        std::vector<cv::Rect> rects;
        cv::Mat scores;
        eb->getBoundingBoxes(En, O, rects, scores);
        pcanbnn_status_t s = alloc_boxes(out, rects.size());
        if (s) return s;
        for (size_t i = 0; i < rects.size(); i++) {
            out->xywh[4 * i] = rects[i].x;
            out->xywh[4 * i + 1] = rects[i].y;
            out->xywh[4 * i + 2] = rects[i].width;
            out->xywh[4 * i + 3] = rects[i].height;
            out->score[i] = scores.empty() ? 1.0f / (1.0f + (float)i) : scores.at<float>((int)i);
        }
        out->n = rects.size();
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_selective_search(const uint8_t *bgr, int w, int h, size_t stride, int max_boxes,
                                                 cvp_boxes_t *out)
{
    pcanbnn_status_t st = check_image("selective search", bgr, w, h, stride);
    if (st) return st;
    ARG_CHECK(out && max_boxes >= 1, "selective search: NULL output or max_boxes < 1");
    return cvp_guard("selective search", [&]() -> pcanbnn_status_t {
        cv::Mat img = view_bgr(bgr, w, h, stride), small;
        double scale = 1.0;
        int side = std::max(w, h);
        if (side > CVP_SS_MAX_SIDE) {
            scale = (double)CVP_SS_MAX_SIDE / side;
            cv::resize(img, small, cv::Size(std::max(1, (int)std::lround(w * scale)), std::max(1, (int)std::lround(h * scale))),
                       0, 0, cv::INTER_AREA);
        } else {
            small = img.clone();
        }
        const double sx = (double)w / small.cols, sy = (double)h / small.rows;
        cv::Ptr<cv::ximgproc::segmentation::SelectiveSearchSegmentation> ss =
            cv::ximgproc::segmentation::createSelectiveSearchSegmentation();
        ss->setBaseImage(small);
        ss->switchToSelectiveSearchFast(150, 150, 0.8f);
        std::vector<cv::Rect> rects;
        {
            /* OpenCV's ranking multiplies each region's level by libc rand() (checked on the installed 4.6
             * build: two runs differ unless srand() is called first). Reseed it for every image so that the
             * output depends on the image only; the lock keeps concurrent calls from interleaving draws. */
            std::lock_guard<std::mutex> lock(rand_lock);
            std::srand(CVP_SS_SEED);
            ss->process(rects);
        }
        size_t n = std::min(rects.size(), (size_t)max_boxes);
        pcanbnn_status_t s = alloc_boxes(out, n);
        if (s) return s;
        for (size_t i = 0; i < n; i++) {
            int x0 = (int)std::lround(rects[i].x * sx), y0 = (int)std::lround(rects[i].y * sy);
            int x1 = (int)std::lround((rects[i].x + rects[i].width) * sx);
            int y1 = (int)std::lround((rects[i].y + rects[i].height) * sy);
            out->xywh[4 * i] = x0;
            out->xywh[4 * i + 1] = y0;
            out->xywh[4 * i + 2] = x1 - x0;
            out->xywh[4 * i + 3] = y1 - y0;
            out->score[i] = 1.0f / (1.0f + (float)i);
        }
        out->n = n;
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_bing_check(const char *dir)
{
    ARG_CHECK(dir && dir[0], "BING: no model folder given (the folder with ObjNessB2W8MAXBGR.*.yml.gz)");
    return cvp_guard("BING", [&]() -> pcanbnn_status_t {
        struct stat st;
        if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode))
            return err_set(PCANBNN_ERR_NOT_FOUND, "BING: model folder '%s' does not exist", dir);
        /* computeSaliency runs all three colour spaces, so all nine files are needed */
        static const char *const space[] = {"MAXBGR", "HSV", "I"};
        static const char *const suffix[] = {".wS1.yml.gz", ".wS2.yml.gz", ".idx.yml.gz"};
        for (const char *c : space)
            for (const char *s : suffix) {
                std::string p = std::string(dir) + "/ObjNessB2W8" + c + s;
                if (!is_file(p)) return err_set(PCANBNN_ERR_NOT_FOUND, "BING: model file '%s' is missing", p.c_str());
            }
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_bing(const uint8_t *bgr, int w, int h, size_t stride, const char *dir, int max_boxes,
                                     cvp_boxes_t *out)
{
    pcanbnn_status_t st = check_image("BING", bgr, w, h, stride);
    if (st) return st;
    ARG_CHECK(out && max_boxes >= 1, "BING: NULL output or max_boxes < 1");
    st = cvp_bing_check(dir);
    if (st) return st;
    return cvp_guard("BING", [&]() -> pcanbnn_status_t {
        cv::Ptr<cv::saliency::ObjectnessBING> bing = cv::saliency::ObjectnessBING::create();
        bing->setTrainingPath(dir);
        std::vector<cv::Vec4i> found;
        cv::Mat img = view_bgr(bgr, w, h, stride).clone();
        bool ok = false;
        run_quietly([&]() { ok = bing->computeSaliency(img, found); });
        if (!ok)
            return err_set(PCANBNN_ERR_BACKEND, "BING: computeSaliency failed with the model in '%s'", dir);
        /* with the model files checked above, no windows is a real answer (images below BING's 16-pixel
         * smallest window give none) */
        size_t n = std::min(found.size(), (size_t)max_boxes);
        pcanbnn_status_t s = alloc_boxes(out, n);
        if (s) return s;
        for (size_t i = 0; i < n; i++) {
            /* BING gives (minX, minY, maxX, maxY), inclusive; its values are ranks, not scores (opencv_contrib#404) */
            const cv::Vec4i &b = found[i];
            out->xywh[4 * i] = b[0];
            out->xywh[4 * i + 1] = b[1];
            out->xywh[4 * i + 2] = b[2] - b[0] + 1;
            out->xywh[4 * i + 3] = b[3] - b[1] + 1;
            out->score[i] = 1.0f / (1.0f + (float)i);
        }
        out->n = n;
        return PCANBNN_OK;
    });
}

extern "C" pcanbnn_status_t cvp_read_bgr(const char *path, uint8_t **bgr, int *w, int *h)
{
    ARG_CHECK(path && bgr && w && h, "cvp_read_bgr: NULL argument");
    return cvp_guard(path, [&]() -> pcanbnn_status_t {
        cv::Mat img;
        pcanbnn_status_t st = cvio_decode(path, 3, img);
        if (!st) st = cvio_copy_pixels(img, path, bgr);
        if (st) return st;
        *w = img.cols;
        *h = img.rows;
        return PCANBNN_OK;
    });
}
