// image_io.cpp — PNG writing and image reading via OpenCV imgcodecs, and the image-decode adapter (cvio_decode)
// with the one error mapping of image_io.h; every entry catches all exceptions.
#include "cv/image_io.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/cxx_guard.hpp"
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

pcanbnn_status_t cvio_decode(const char *path, int channels, cv::Mat &img)
{
    img.release();
    if (!path || (channels != 1 && channels != 3))
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "cvio_decode: NULL path or channels %d (1 or 3)", channels);
    struct stat sb;
    if (stat(path, &sb) != 0) {
        if (errno == ENOENT || errno == ENOTDIR) return err_set(PCANBNN_ERR_NOT_FOUND, "%s: no such image file", path);
        return err_set(PCANBNN_ERR_IO, "%s: cannot read the image file: %s", path, strerror(errno));
    }
    /* a regular file that opens (the kind and the open error in fio_open_input's words), and the pixel cap */
    pcanbnn_status_t st = cvio_check_image(path);
    if (st) return st;
    return cxx_guard("OpenCV", path, [&]() -> pcanbnn_status_t {
        img = cv::imread(path, channels == 3 ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
        if (img.empty() || img.type() != (channels == 3 ? CV_8UC3 : CV_8UC1)) {
            img.release();
            return err_set(PCANBNN_ERR_FORMAT, "%s: not an image (no decoder of OpenCV reads it)", path);
        }
        return PCANBNN_OK;
    });
}

pcanbnn_status_t cvio_copy_pixels(const cv::Mat &img, const char *path, uint8_t **pix)
{
    const size_t row = (size_t)img.cols * img.elemSize();
    uint8_t *out = static_cast<uint8_t *>(std::malloc(row * (size_t)img.rows + 1));
    if (!out) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory for a %d × %d image", path, img.cols, img.rows);
    for (int r = 0; r < img.rows; r++) std::memcpy(out + (size_t)r * row, img.ptr(r), row);
    *pix = out;
    return PCANBNN_OK;
}

extern "C" pcanbnn_status_t cvio_read_image(const char *path, int channels, uint8_t **pix, int *width, int *height)
{
    if (!path || !pix || !width || !height || (channels != 1 && channels != 3))
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "cvio_read_image: bad arguments");
    return cxx_guard("OpenCV", path, [&]() -> pcanbnn_status_t {
        cv::Mat m;
        pcanbnn_status_t st = cvio_decode(path, channels, m);
        if (st) return st;
        if (channels == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
        if ((st = cvio_copy_pixels(m, path, pix))) return st;
        *width = m.cols;
        *height = m.rows;
        return PCANBNN_OK;
    });
}
