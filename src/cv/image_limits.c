/* image_limits.c — the pixel-count cap on input images, checked from the file's header before any decoder runs
 * (a 1 MB PNG can claim 20000 × 20000 pixels and drive the decoder to gigabytes). */
#include <fcntl.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error.h"
#include "core/fileio.h"
#include "cv/image_io.h"

static uint64_t max_pixels_set; /* 0: default or PCANBNN_MAX_IMAGE_PIXELS */

PCANBNN_API void pcanbnn_set_max_image_pixels(uint64_t max_pixels)
{
    __atomic_store_n(&max_pixels_set, max_pixels, __ATOMIC_RELAXED);
}

PCANBNN_API uint64_t pcanbnn_max_image_pixels(void)
{
    uint64_t v = __atomic_load_n(&max_pixels_set, __ATOMIC_RELAXED);
    if (v) return v;
    const char *e = getenv("PCANBNN_MAX_IMAGE_PIXELS");
    if (e && e[0]) {
        char *end;
        unsigned long long x = strtoull(e, &end, 10);
        if (*end == '\0' && x > 0) return (uint64_t)x;
    }
    return PCANBNN_DEFAULT_MAX_IMAGE_PIXELS;
}

static uint32_t be16(const uint8_t *p) { return (uint32_t)p[0] << 8 | p[1]; }
static uint32_t be32(const uint8_t *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }
static uint32_t le16(const uint8_t *p) { return (uint32_t)p[1] << 8 | p[0]; }
static uint32_t le32(const uint8_t *p) { return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0]; }

/* PNM header numbers: skip blanks and '#' comments */
static int pnm_number(const uint8_t *b, size_t n, size_t *at, uint64_t *v)
{
    size_t i = *at;
    for (;;) {
        while (i < n && (b[i] == ' ' || b[i] == '\t' || b[i] == '\n' || b[i] == '\r')) i++;
        if (i < n && b[i] == '#') {
            while (i < n && b[i] != '\n') i++;
            continue;
        }
        break;
    }
    if (i >= n || b[i] < '0' || b[i] > '9') return 0;
    uint64_t x = 0;
    while (i < n && b[i] >= '0' && b[i] <= '9') {
        if (x > UINT64_MAX / 10 - 9) return 0;
        x = x * 10 + (uint64_t)(b[i++] - '0');
    }
    *v = x;
    *at = i;
    return 1;
}

int cvio_header_size(const uint8_t *b, size_t n, uint64_t *w, uint64_t *h)
{
    if (n >= 24 && !memcmp(b, "\x89PNG\r\n\x1a\n", 8) && !memcmp(b + 12, "IHDR", 4)) {
        *w = be32(b + 16);
        *h = be32(b + 20);
        return 1;
    }
    if (n >= 4 && b[0] == 0xFF && b[1] == 0xD8) { /* JPEG: walk the markers to the first SOFn */
        size_t i = 2;
        while (i + 4 <= n) {
            if (b[i] != 0xFF) return 0;
            uint8_t mk = b[i + 1];
            if (mk == 0xFF) {
                i++;
                continue;
            }
            if (mk == 0xD8 || (mk >= 0xD0 && mk <= 0xD7) || mk == 0x01) {
                i += 2;
                continue;
            }
            uint32_t len = be16(b + i + 2);
            if (len < 2) return 0;
            if (mk >= 0xC0 && mk <= 0xCF && mk != 0xC4 && mk != 0xC8 && mk != 0xCC) {
                if (i + 9 > n) return 0;
                *h = be16(b + i + 5);
                *w = be16(b + i + 7);
                return 1;
            }
            i += 2 + (size_t)len;
        }
        return 0;
    }
    if (n >= 26 && b[0] == 'B' && b[1] == 'M') {
        uint32_t hs = le32(b + 14);
        if (hs == 12) {
            *w = le16(b + 18);
            *h = le16(b + 20);
        } else {
            int32_t ww = (int32_t)le32(b + 18), hh = (int32_t)le32(b + 22);
            *w = (uint64_t)(ww < 0 ? -(int64_t)ww : ww);
            *h = (uint64_t)(hh < 0 ? -(int64_t)hh : hh);
        }
        return 1;
    }
    if (n >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') {
        size_t at = 2;
        return pnm_number(b, n, &at, w) && pnm_number(b, n, &at, h);
    }
    if (n >= 10 && (!memcmp(b, "GIF87a", 6) || !memcmp(b, "GIF89a", 6))) {
        *w = le16(b + 6);
        *h = le16(b + 8);
        return 1;
    }
    return 0;
}

pcanbnn_status_t cvio_check_image(const char *path)
{
    int fd = -1;
    uint64_t size = 0;
    pcanbnn_status_t st = fio_open_input(path, &fd, &size);
    if (st) return st;
    uint8_t buf[65536];
    size_t n = 0;
    while (n < sizeof buf) {
        ssize_t k = read(fd, buf + n, sizeof buf - n);
        if (k <= 0) break;
        n += (size_t)k;
    }
    close(fd);
    uint64_t w = 0, h = 0, cap = pcanbnn_max_image_pixels();
    if (cvio_header_size(buf, n, &w, &h) && w && h && w > cap / h)
        return err_set(PCANBNN_ERR_FORMAT,
                       "%s: the header says %" PRIu64 " x %" PRIu64 " pixels, more than the limit of %" PRIu64
                       " (PCANBNN_MAX_IMAGE_PIXELS or pcanbnn_set_max_image_pixels)",
                       path, w, h, cap);
    return PCANBNN_OK;
}
