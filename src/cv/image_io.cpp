// image_io.cpp — PNG writing and image reading via OpenCV imgcodecs; every entry catches all exceptions.
#include "cv/image_io.h"

#include <cstdlib>
#include <cstring>
#include <exception>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fileio.h"

extern "C" pcanbnn_status_t cvio_write_png(const char *path, const uint8_t *pix, int width, int height,
                                           int channels)
{
    if (!path || !pix || width <= 0 || height <= 0 || (channels != 1 && channels != 3))
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "cvio_write_png: bad arguments");
    try {
        cv::Mat src(height, width, channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<uint8_t *>(pix));
        cv::Mat bgr;
        if (channels == 3) cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
        else bgr = src;
        std::vector<uchar> buf;
        std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 3};
        if (!cv::imencode(".png", bgr, buf, params))
            return err_set(PCANBNN_ERR_BACKEND, "%s: OpenCV could not encode a PNG", path);
        return fio_write_file(path, buf.data(), buf.size());
    } catch (const std::bad_alloc &) {
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory encoding a PNG", path);
    } catch (const std::exception &e) {
        return err_set(PCANBNN_ERR_BACKEND, "%s: OpenCV: %s", path, e.what());
    } catch (...) {
        return err_set(PCANBNN_ERR_BACKEND, "%s: unknown exception encoding a PNG", path);
    }
}

extern "C" pcanbnn_status_t cvio_read_image(const char *path, int channels, uint8_t **pix, int *width, int *height)
{
    if (!path || !pix || !width || !height || (channels != 1 && channels != 3))
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "cvio_read_image: bad arguments");
    pcanbnn_status_t st = cvio_check_image(path);
    if (st) return st;
    try {
        cv::Mat m = cv::imread(path, channels == 3 ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
        if (m.empty()) return err_set(PCANBNN_ERR_NOT_FOUND, "%s: not found or not a readable image", path);
        if (channels == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
        size_t n = (size_t)m.rows * m.cols * channels;
        uint8_t *out = static_cast<uint8_t *>(std::malloc(n));
        if (!out) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
        for (int r = 0; r < m.rows; r++) std::memcpy(out + (size_t)r * m.cols * channels, m.ptr(r), (size_t)m.cols * channels);
        *pix = out;
        *width = m.cols;
        *height = m.rows;
        return PCANBNN_OK;
    } catch (const std::bad_alloc &) {
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory reading an image", path);
    } catch (const std::exception &e) {
        return err_set(PCANBNN_ERR_BACKEND, "%s: OpenCV: %s", path, e.what());
    } catch (...) {
        return err_set(PCANBNN_ERR_BACKEND, "%s: unknown exception reading an image", path);
    }
}
