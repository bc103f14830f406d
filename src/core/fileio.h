/* fileio.h — atomic file writes, read-only memory maps and the CRC-32C checksum used by every file format. */
#ifndef PCANBNN_FILEIO_H
#define PCANBNN_FILEIO_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* CRC-32C (Castagnoli) of data, continuing from `crc` (start with 0). Hardware instruction where available. */
uint32_t fio_crc32c(uint32_t crc, const void *data, size_t len);

/* An atomic writer: bytes go to a new temporary file "<path>.tmp.XXXXXX" in the target's folder (created with
 * O_EXCL | O_NOFOLLOW semantics: a planted file or symlink of that name is never written through), and only
 * fio_writer_commit() fsyncs and renames it over `path`; fio_writer_abort() (or any failure) removes the temporary
 * file and leaves `path` untouched. A `path` that exists and is not a regular file (a device, a FIFO, a folder)
 * is refused (fio_check_output). */
typedef struct fio_writer fio_writer_t;
pcanbnn_status_t fio_writer_open(fio_writer_t **out, const char *path);
pcanbnn_status_t fio_writer_write(fio_writer_t *w, const void *data, size_t len);
/* Bytes written so far (the offset of the next write). */
uint64_t fio_writer_offset(const fio_writer_t *w);
/* Running CRC-32C of everything written since open. */
uint32_t fio_writer_crc(const fio_writer_t *w);
pcanbnn_status_t fio_writer_commit(fio_writer_t *w); /* frees w in all cases */
void fio_writer_abort(fio_writer_t *w);              /* frees w; NULL is a no-op */

/* Check, before long work starts, that `path` can be written by fio_writer_open: it is not an existing
 * non-regular file, and its folder exists and is writable. */
pcanbnn_status_t fio_check_output(const char *path);

/* Write a whole buffer atomically. */
pcanbnn_status_t fio_write_file(const char *path, const void *data, size_t len);

/* Inputs: every reader opens files through fio_open_input, which refuses anything but a regular file (a FIFO,
 * a device such as /dev/zero, a folder) before blocking on it: it checks with stat, opens with O_NONBLOCK and
 * checks the opened descriptor again. On success *fd is the descriptor (blocking again) and *size its size. */
pcanbnn_status_t fio_open_input(const char *path, int *fd, uint64_t *size);

/* A read-only memory map of a whole file (a regular file, see fio_open_input). */
typedef struct fio_map {
    const uint8_t *data;
    size_t size;
} fio_map_t;
pcanbnn_status_t fio_map_open(fio_map_t *m, const char *path);
void fio_map_close(fio_map_t *m);

/* Read a whole regular file into a malloc'ed, NUL-terminated buffer (caller frees). A file larger than
 * `max_bytes` is refused before anything is read (PCANBNN_ERR_FORMAT, naming both sizes). */
pcanbnn_status_t fio_read_file_max(const char *path, size_t max_bytes, char **out, size_t *len);
/* fio_read_file_max with FIO_READ_MAX (1 GiB). */
#define FIO_READ_MAX ((size_t)1 << 30)
/* caps of the text readers: data tables (poses, image lists, caches) and small settings files (manifest, world) */
#define FIO_TEXT_MAX ((size_t)256 << 20)
#define FIO_CONFIG_MAX ((size_t)1 << 20)
pcanbnn_status_t fio_read_file(const char *path, char **out, size_t *len);
/* A text file: fio_read_file_max, and a NUL byte anywhere is refused (PCANBNN_ERR_FORMAT, "line N: NUL byte"),
 * so that every text reader stops on NUL the same way. */
pcanbnn_status_t fio_read_text(const char *path, size_t max_bytes, char **out, size_t *len);
/* The same check on text already in memory: the first NUL in text[0, len) is an error naming `path` and its
 * line; PCANBNN_OK when there is none. */
pcanbnn_status_t fio_text_check(const char *path, const char *text, size_t len);

#ifdef __cplusplus
}
#endif

#endif
