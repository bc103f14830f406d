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

/* An atomic writer: bytes go to "<path>.tmp.<pid>" and only fio_writer_commit() fsyncs and renames it over
 * `path`; fio_writer_abort() (or any failure) removes the temporary file and leaves `path` untouched. */
typedef struct fio_writer fio_writer_t;
pcanbnn_status_t fio_writer_open(fio_writer_t **out, const char *path);
pcanbnn_status_t fio_writer_write(fio_writer_t *w, const void *data, size_t len);
/* Bytes written so far (the offset of the next write). */
uint64_t fio_writer_offset(const fio_writer_t *w);
/* Running CRC-32C of everything written since open. */
uint32_t fio_writer_crc(const fio_writer_t *w);
pcanbnn_status_t fio_writer_commit(fio_writer_t *w); /* frees w in all cases */
void fio_writer_abort(fio_writer_t *w);              /* frees w; NULL is a no-op */

/* Write a whole buffer atomically. */
pcanbnn_status_t fio_write_file(const char *path, const void *data, size_t len);

/* A read-only memory map of a whole file. */
typedef struct fio_map {
    const uint8_t *data;
    size_t size;
} fio_map_t;
pcanbnn_status_t fio_map_open(fio_map_t *m, const char *path);
void fio_map_close(fio_map_t *m);

/* Read a whole file into a malloc'ed, NUL-terminated buffer (caller frees). */
pcanbnn_status_t fio_read_file(const char *path, char **out, size_t *len);

#ifdef __cplusplus
}
#endif

#endif
