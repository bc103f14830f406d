/* fileio.c — atomic writes (temp file, fsync, rename), read-only maps, CRC-32C. */
#define _GNU_SOURCE
#include "core/fileio.h"

#include <errno.h>
#include <pthread.h>
#include <fcntl.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#if defined(__SSE4_2__)
#include <nmmintrin.h>
#endif

#include "core/error.h"

static uint32_t crc_table[8][256];
static pthread_once_t crc_once = PTHREAD_ONCE_INIT;

static void crc_init(void)
{
    for (uint32_t i = 0; i < 256; i++) {
        uint32_t c = i;
        for (int k = 0; k < 8; k++) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
        crc_table[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; i++)
        for (int t = 1; t < 8; t++) crc_table[t][i] = (crc_table[t - 1][i] >> 8) ^ crc_table[0][crc_table[t - 1][i] & 0xFF];
}

uint32_t fio_crc32c(uint32_t crc, const void *data, size_t len)
{
    const uint8_t *p = (const uint8_t *)data;
    crc = ~crc;
#if defined(__SSE4_2__) && defined(__x86_64__)
    uint64_t c = crc;
    while (len >= 8) {
        uint64_t v;
        memcpy(&v, p, 8);
        c = _mm_crc32_u64(c, v);
        p += 8;
        len -= 8;
    }
    crc = (uint32_t)c;
    while (len--) crc = _mm_crc32_u8(crc, *p++);
#else
    pthread_once(&crc_once, crc_init);
    while (len >= 8) {
        uint32_t lo, hi;
        memcpy(&lo, p, 4);
        memcpy(&hi, p + 4, 4);
        lo ^= crc;
        crc = crc_table[7][lo & 0xFF] ^ crc_table[6][(lo >> 8) & 0xFF] ^ crc_table[5][(lo >> 16) & 0xFF] ^
              crc_table[4][lo >> 24] ^ crc_table[3][hi & 0xFF] ^ crc_table[2][(hi >> 8) & 0xFF] ^
              crc_table[1][(hi >> 16) & 0xFF] ^ crc_table[0][hi >> 24];
        p += 8;
        len -= 8;
    }
    while (len--) crc = (crc >> 8) ^ crc_table[0][(crc ^ *p++) & 0xFF];
#endif
    (void)crc_once;
    (void)crc_init;
    return ~crc;
}

struct fio_writer {
    int fd;
    uint64_t offset;
    uint32_t crc;
    char *path;
    char *tmp;
};

pcanbnn_status_t fio_writer_open(fio_writer_t **out, const char *path)
{
    ARG_CHECK(out && path && path[0], "fio_writer_open: empty path");
    fio_writer_t *w = calloc(1, sizeof *w);
    if (!w) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    size_t n = strlen(path) + 32;
    w->path = strdup(path);
    w->tmp = malloc(n);
    if (!w->path || !w->tmp) {
        free(w->path);
        free(w->tmp);
        free(w);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    snprintf(w->tmp, n, "%s.tmp.%ld", path, (long)getpid());
    w->fd = open(w->tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (w->fd < 0) {
        pcanbnn_status_t st = err_set(PCANBNN_ERR_IO, "%s: cannot create temporary file: %s", w->tmp, strerror(errno));
        free(w->path);
        free(w->tmp);
        free(w);
        return st;
    }
    *out = w;
    return PCANBNN_OK;
}

pcanbnn_status_t fio_writer_write(fio_writer_t *w, const void *data, size_t len)
{
    const uint8_t *p = (const uint8_t *)data;
    w->crc = fio_crc32c(w->crc, data, len);
    while (len) {
        ssize_t k = write(w->fd, p, len > (1u << 30) ? (1u << 30) : len);
        if (k < 0) {
            if (errno == EINTR) continue;
            return err_set(PCANBNN_ERR_IO, "%s: write failed: %s", w->path, strerror(errno));
        }
        p += k;
        len -= (size_t)k;
        w->offset += (uint64_t)k;
    }
    return PCANBNN_OK;
}

uint64_t fio_writer_offset(const fio_writer_t *w) { return w->offset; }
uint32_t fio_writer_crc(const fio_writer_t *w) { return w->crc; }

static void writer_free(fio_writer_t *w)
{
    free(w->path);
    free(w->tmp);
    free(w);
}

void fio_writer_abort(fio_writer_t *w)
{
    if (!w) return;
    if (w->fd >= 0) close(w->fd);
    unlink(w->tmp);
    writer_free(w);
}

pcanbnn_status_t fio_writer_commit(fio_writer_t *w)
{
    pcanbnn_status_t st = PCANBNN_OK;
    if (fsync(w->fd) != 0) st = err_set(PCANBNN_ERR_IO, "%s: fsync failed: %s", w->path, strerror(errno));
    if (close(w->fd) != 0 && st == PCANBNN_OK)
        st = err_set(PCANBNN_ERR_IO, "%s: close failed: %s", w->path, strerror(errno));
    w->fd = -1;
    if (st == PCANBNN_OK && rename(w->tmp, w->path) != 0)
        st = err_set(PCANBNN_ERR_IO, "%s: rename from %s failed: %s", w->path, w->tmp, strerror(errno));
    if (st != PCANBNN_OK) {
        unlink(w->tmp);
    } else {
        /* make the rename durable: fsync the folder */
        char *dir = strdup(w->path);
        if (dir) {
            int dfd = open(dirname(dir), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
            if (dfd >= 0) {
                fsync(dfd);
                close(dfd);
            }
            free(dir);
        }
    }
    writer_free(w);
    return st;
}

pcanbnn_status_t fio_write_file(const char *path, const void *data, size_t len)
{
    fio_writer_t *w = NULL;
    pcanbnn_status_t st = fio_writer_open(&w, path);
    if (st) return st;
    st = fio_writer_write(w, data, len);
    if (st) {
        fio_writer_abort(w);
        return st;
    }
    return fio_writer_commit(w);
}

pcanbnn_status_t fio_map_open(fio_map_t *m, const char *path)
{
    ARG_CHECK(m && path, "fio_map_open: NULL argument");
    m->data = NULL;
    m->size = 0;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return err_set(errno == ENOENT ? PCANBNN_ERR_NOT_FOUND : PCANBNN_ERR_IO, "%s: cannot open: %s", path,
                       strerror(errno));
    struct stat sb;
    if (fstat(fd, &sb) != 0) {
        close(fd);
        return err_set(PCANBNN_ERR_IO, "%s: cannot stat: %s", path, strerror(errno));
    }
    if (sb.st_size == 0) {
        close(fd);
        static const uint8_t empty[1];
        m->data = empty;
        return PCANBNN_OK;
    }
    void *p = mmap(NULL, (size_t)sb.st_size, PROT_READ, MAP_PRIVATE, fd, 0);
    close(fd);
    if (p == MAP_FAILED) return err_set(PCANBNN_ERR_IO, "%s: cannot map: %s", path, strerror(errno));
    m->data = (const uint8_t *)p;
    m->size = (size_t)sb.st_size;
    return PCANBNN_OK;
}

void fio_map_close(fio_map_t *m)
{
    if (m && m->data && m->size) munmap((void *)m->data, m->size);
    if (m) {
        m->data = NULL;
        m->size = 0;
    }
}

pcanbnn_status_t fio_read_file(const char *path, char **out, size_t *len)
{
    ARG_CHECK(path && out, "fio_read_file: NULL argument");
    FILE *f = fopen(path, "rb");
    if (!f)
        return err_set(errno == ENOENT ? PCANBNN_ERR_NOT_FOUND : PCANBNN_ERR_IO, "%s: cannot open: %s", path,
                       strerror(errno));
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    while (buf) {
        size_t k = fread(buf + n, 1, cap - n, f);
        n += k;
        if (n < cap) break;
        cap *= 2;
        char *nb = realloc(buf, cap + 1);
        if (!nb) {
            free(buf);
            buf = NULL;
        } else {
            buf = nb;
        }
    }
    int err = ferror(f);
    fclose(f);
    if (!buf) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    if (err) {
        free(buf);
        return err_set(PCANBNN_ERR_IO, "%s: read error", path);
    }
    buf[n] = '\0';
    *out = buf;
    if (len) *len = n;
    return PCANBNN_OK;
}
