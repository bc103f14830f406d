/* image_io.h — 8-bit image files through OpenCV imgcodecs (internal C interface over C++). */
#ifndef PCANBNN_CV_IMAGE_IO_H
#define PCANBNN_CV_IMAGE_IO_H

#include <stdint.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Write pix (height × width × channels bytes, row-major; channels 1 = gray, 3 = RGB) as a PNG file, atomically
 * (core/fileio.h). The encoding is deterministic: the same pixels give the same bytes. */
pcanbnn_status_t cvio_write_png(const char *path, const uint8_t *pix, int width, int height, int channels);

/* Read an image file (any format imgcodecs decodes) as 8-bit gray (channels = 1) or RGB (channels = 3).
 * *pix is malloc'ed (height × width × channels), caller frees with free(). */
pcanbnn_status_t cvio_read_image(const char *path, int channels, uint8_t **pix, int *width, int *height);

/* Before decoding: `path` must be a regular file, and when its header gives the size (PNG, JPEG, BMP, PNM, GIF,
 * TIFF is left to OpenCV) width × height must not exceed pcanbnn_max_image_pixels() (PCANBNN_ERR_FORMAT naming
 * both). Reads at most 64 KiB. */
pcanbnn_status_t cvio_check_image(const char *path);
/* Parse width and height from the first n bytes of an image file: 1 when found, 0 for an unknown format or a
 * header that does not say (also the fuzz target's entry, tests/fuzz/fuzz_image_header.c). */
int cvio_header_size(const uint8_t *b, size_t n, uint64_t *width, uint64_t *height);

#ifdef __cplusplus
}
#endif

#endif
