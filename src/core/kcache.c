/* kcache.c — kernel cache entries and folder (see kcache.h). */
#define _DEFAULT_SOURCE
#include "core/kcache.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/fileio.h"

static const char CLC_MAGIC[8] = {'P', 'C', 'N', 'B', 'C', 'L', 'B', '1'};

const char *clc_entry_check(const uint8_t *data, size_t size, uint64_t key)
{
    if (size < CLC_HEADER || memcmp(data, CLC_MAGIC, 8)) return "bad header";
    uint64_t k, n;
    uint32_t crc, zero;
    memcpy(&k, data + 8, 8);
    memcpy(&n, data + 16, 8);
    memcpy(&crc, data + 24, 4);
    memcpy(&zero, data + 28, 4);
    if (k != key) return "key mismatch";
    if (n != size - CLC_HEADER) return "size mismatch (truncated?)";
    if (n == 0) return "empty binary";
    if (zero != 0) return "bad header";
    if (fio_crc32c(0, data + CLC_HEADER, (size_t)n) != crc) return "checksum mismatch";
    return NULL;
}

void clc_entry_header(uint8_t hdr[CLC_HEADER], uint64_t key, const uint8_t *bin, size_t size)
{
    uint64_t s64 = size;
    uint32_t crc = fio_crc32c(0, bin, size), zero = 0;
    memcpy(hdr, CLC_MAGIC, 8);
    memcpy(hdr + 8, &key, 8);
    memcpy(hdr + 16, &s64, 8);
    memcpy(hdr + 24, &crc, 4);
    memcpy(hdr + 28, &zero, 4);
}

const char *clc_dir_prepare(const char *dir, int create)
{
    static __thread char why[1200];
    char tmp[1024];
    if (snprintf(tmp, sizeof tmp, "%s", dir) >= (int)sizeof tmp) return "path too long";
    if (create) {
        for (char *p = tmp + 1; *p; p++) {
            if (*p == '/') {
                *p = 0;
                if (mkdir(tmp, 0755) != 0 && errno != EEXIST) {
                    snprintf(why, sizeof why, "cannot create %s: %s", tmp, strerror(errno));
                    return why;
                }
                *p = '/';
            }
        }
        if (mkdir(tmp, 0700) != 0 && errno != EEXIST) {
            snprintf(why, sizeof why, "cannot create: %s", strerror(errno));
            return why;
        }
    }
    struct stat sb;
    if (lstat(dir, &sb) != 0) {
        snprintf(why, sizeof why, "%s", strerror(errno));
        return why;
    }
    if (S_ISLNK(sb.st_mode)) return "is a symbolic link";
    if (!S_ISDIR(sb.st_mode)) return "is not a folder";
    if (sb.st_uid != geteuid()) {
        snprintf(why, sizeof why, "owned by uid %ld, not by this user (uid %ld)", (long)sb.st_uid, (long)geteuid());
        return why;
    }
    if (sb.st_mode & (S_IWGRP | S_IWOTH)) {
        snprintf(why, sizeof why, "writable by %s (mode %03o)", sb.st_mode & S_IWOTH ? "others" : "its group",
                 (unsigned)(sb.st_mode & 0777));
        return why;
    }
    return NULL;
}
