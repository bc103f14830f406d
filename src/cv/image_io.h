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

#ifdef __cplusplus
}
#endif

#endif
