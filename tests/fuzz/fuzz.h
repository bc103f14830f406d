/* fuzz.h — shared pieces of the fuzz targets (tests/fuzz/fuzz_*.c). Each target defines
 * LLVMFuzzerTestOneInput; it is linked with libFuzzer (clang, `make fuzz`) or with replay.c (gcc, `make test`,
 * which replays the seed corpus and every found input under tests/fuzz/regress/).
 *
 * FUZZ_FIX_CRC (the *_crc targets): the target recomputes the input's checksums before parsing, so that mutated
 * inputs get past the CRC checks and reach the parser behind them. */
#ifndef PCANBNN_FUZZ_H
#define PCANBNN_FUZZ_H

#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/fileio.h"
#include "pcanbnn/core.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static inline void fuzz_quiet_log(void *user, pcanbnn_log_level_t level, const char *line)
{
    (void)user;
    (void)level;
    (void)line;
}

/* A private folder for this process's files (created once, removed at exit). */
static char fuzz_dir_path[256];
static inline void fuzz_dir_cleanup(void)
{
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", fuzz_dir_path);
    if (fuzz_dir_path[0]) (void)!system(cmd);
}
static inline const char *fuzz_dir(void)
{
    if (!fuzz_dir_path[0]) {
        const char *t = getenv("TMPDIR");
        snprintf(fuzz_dir_path, sizeof fuzz_dir_path, "%s/pcanbnn-fuzz-XXXXXX", t && t[0] ? t : "/tmp");
        if (!mkdtemp(fuzz_dir_path)) abort();
        atexit(fuzz_dir_cleanup);
        pcanbnn_set_log(fuzz_quiet_log, NULL, PCANBNN_LOG_ERROR);
    }
    return fuzz_dir_path;
}

/* Write data to NAME inside the private folder (NAME may contain sub-folders); returns the path. */
static inline const char *fuzz_file(const char *name, const void *data, size_t size)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", fuzz_dir(), name);
    for (char *q = path + strlen(fuzz_dir()) + 1; *q; q++) /* sub-folders of NAME */
        if (*q == '/') {
            *q = '\0';
            mkdir(path, 0700);
            *q = '/';
        }
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    if (size && fwrite(data, 1, size, f) != size) abort();
    fclose(f);
    return path;
}

static inline uint32_t fuzz_get_u32(const uint8_t *p)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}
static inline uint64_t fuzz_get_u64(const uint8_t *p)
{
    uint64_t v;
    memcpy(&v, p, 8);
    return v;
}
static inline void fuzz_put_u32(uint8_t *p, uint32_t v) { memcpy(p, &v, 4); }

/* The *_crc targets of the sectioned files (map, codec and feature files: core/container.h; keypoint store): a
 * 128-byte header whose u32 at offset 20 is the section count (at most max_sections used) and whose last u32 is the
 * CRC-32C of its first 124 bytes and the table; the table (24-byte entries: id, CRC-32C, offset, size) follows.
 * Recompute every CRC the bytes allow. */
static inline void fuzz_fix_sectioned(uint8_t *b, size_t n, uint32_t max_sections)
{
    if (n < 128) return;
    uint32_t ns = fuzz_get_u32(b + 20);
    if (ns > max_sections) ns = max_sections;
    if (n < 128 + (size_t)ns * 24) return;
    for (uint32_t i = 0; i < ns; i++) {
        uint8_t *e = b + 128 + 24 * i;
        uint64_t off = fuzz_get_u64(e + 8), sz = fuzz_get_u64(e + 16);
        if (off <= n && sz <= n - off) fuzz_put_u32(e + 4, fio_crc32c(0, b + off, (size_t)sz));
    }
    fuzz_put_u32(b + 124, fio_crc32c(fio_crc32c(0, b, 124), b + 128, (size_t)ns * 24));
}

/* A writable copy of the input (the callers may fix checksums in it). */
static inline uint8_t *fuzz_copy(const uint8_t *data, size_t size)
{
    uint8_t *b = malloc(size ? size : 1);
    if (!b) abort();
    if (size) memcpy(b, data, size);
    return b;
}

#endif
