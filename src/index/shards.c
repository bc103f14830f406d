/* shards.c — sharded maps: the shard manifest (read, verify, write), splitting a map by image id, loading one
 * shard with its identity checked against the manifest.
 *
 * The manifest is a text file (dir/shards.manifest), one record per line, fields separated by single spaces:
 *
 *   pcanbnn-shards 1
 *   method bodw20
 *   images 1000
 *   codec 0x1a2b3c4d 123456            (CRC-32C and size of the embedded codec; "codec 0x00000000 0": none)
 *   shards 3
 *   shard 0 first 0 images 334 bytes 98304 checksum 0x89abcdef file shard-000.map
 *   ...
 *   end 0x01234567                      (CRC-32C of every byte before this line)
 *
 * A shard's checksum is its map file's header CRC, which covers the section table and so every section's CRC:
 * checking it is O(1), and pcanbnn_map_load then verifies the sections themselves. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/error.h"
#include "core/fileio.h"
#include "index/map.h"

#define MANIFEST_NAME "shards.manifest"
#define MANIFEST_MAGIC "pcanbnn-shards"
#define MANIFEST_VERSION 1
#define SHARD_FILE_MAX 256

struct pcanbnn_shards {
    char *dir;
    char method[32];
    uint64_t images;
    uint32_t codec_crc;
    uint64_t codec_bytes;
    size_t n;
    pcanbnn_shard_info_t *info;
    char *strings; /* file names and paths */
};

static pcanbnn_status_t oom(void) { return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "shards: out of memory"); }

/* One line of the manifest starting at *p (advanced past its newline) into line (NUL-terminated). */
static int next_line(const char **p, const char *end, char *line, size_t cap)
{
    if (*p >= end) return 0;
    const char *nl = memchr(*p, '\n', (size_t)(end - *p));
    size_t len = nl ? (size_t)(nl - *p) : (size_t)(end - *p);
    if (len >= cap) len = cap - 1;
    memcpy(line, *p, len);
    line[len] = '\0';
    *p = nl ? nl + 1 : end;
    return 1;
}

static int valid_file_name(const char *f)
{
    if (!f[0] || strlen(f) >= SHARD_FILE_MAX || strchr(f, '/') || !strcmp(f, ".") || !strcmp(f, "..")) return 0;
    for (const char *c = f; *c; c++)
        if (*c <= ' ' || *c == 0x7f) return 0;
    return 1;
}

PCANBNN_API pcanbnn_status_t pcanbnn_shards_open_memory(pcanbnn_shards_t **out, const void *data, size_t size,
                                                        const char *dir)
{
    ARG_CHECK(out && (data || !size) && dir, "pcanbnn_shards_open_memory: NULL argument");
    const char *txt = data, *end = txt + size, *p = txt;
    char line[1024];
    const char *src = dir; /* named in every message */
    /* the checksum line is the last one */
    const char *last = end;
    while (last > txt && last[-1] == '\n') last--;
    const char *ls = last;
    while (ls > txt && ls[-1] != '\n') ls--;
    unsigned crc_file = 0;
    /* the bytes need not end in a NUL (a memory buffer): the last line is parsed from a bounded copy */
    char endl[32];
    const size_t ll = (size_t)(last - ls) < sizeof endl - 1 ? (size_t)(last - ls) : sizeof endl - 1;
    memcpy(endl, ls, ll);
    endl[ll] = '\0';
    if (ls == txt || sscanf(endl, "end 0x%8x", &crc_file) != 1)
        return err_set(PCANBNN_ERR_FORMAT, "%s: shard manifest without its closing 'end' line (truncated?)", src);
    if (fio_crc32c(0, txt, (size_t)(ls - txt)) != crc_file)
        return err_set(PCANBNN_ERR_CHECKSUM, "%s: shard manifest checksum mismatch", src);
    end = ls;
    pcanbnn_shards_t *s = calloc(1, sizeof *s);
    if (!s) return oom();
    int version = 0;
    unsigned long long images = 0, codec_bytes = 0;
    unsigned codec_crc = 0;
    size_t n = 0;
    pcanbnn_status_t st = PCANBNN_OK;
    if (!next_line(&p, end, line, sizeof line) || sscanf(line, MANIFEST_MAGIC " %d", &version) != 1)
        st = err_set(PCANBNN_ERR_FORMAT, "%s: not a pcanbnn shard manifest", src);
    else if (version != MANIFEST_VERSION)
        st = err_set(PCANBNN_ERR_VERSION, "%s: shard manifest version %d, this library reads version %d", src, version,
                     MANIFEST_VERSION);
    else if (!next_line(&p, end, line, sizeof line) || sscanf(line, "method %31s", s->method) != 1 ||
             !next_line(&p, end, line, sizeof line) || sscanf(line, "images %llu", &images) != 1 ||
             !next_line(&p, end, line, sizeof line) ||
             sscanf(line, "codec 0x%8x %llu", &codec_crc, &codec_bytes) != 2 ||
             !next_line(&p, end, line, sizeof line) || sscanf(line, "shards %zu", &n) != 1 || n == 0 ||
             n > (size_t)1 << 20 || n > (size_t)(end - p) / 40) /* a shard line has more than 40 bytes: no
                                                                    allocation beyond what the text can describe */
        st = err_set(PCANBNN_ERR_FORMAT, "%s: shard manifest: damaged header lines", src);
    size_t dl = strlen(dir);
    if (!st) {
        s->info = calloc(n, sizeof *s->info);
        s->strings = malloc(n * (2 * SHARD_FILE_MAX + dl + 2));
        s->dir = malloc(dl + 1);
        if (!s->info || !s->strings || !s->dir) st = oom();
        else memcpy(s->dir, dir, dl + 1);
    }
    char *str = s->strings;
    uint64_t next_first = 0;
    for (size_t i = 0; i < n && !st; i++) {
        size_t idx;
        unsigned long long first, im, bytes;
        unsigned ck;
        char file[SHARD_FILE_MAX + 1];
        if (!next_line(&p, end, line, sizeof line) ||
            sscanf(line, "shard %zu first %llu images %llu bytes %llu checksum 0x%8x file %256s", &idx, &first, &im,
                   &bytes, &ck, file) != 6 ||
            idx != i || !valid_file_name(file)) {
            st = err_set(PCANBNN_ERR_FORMAT, "%s: shard manifest: line for shard %zu is damaged", src, i);
            break;
        }
        if (first != next_first) {
            st = err_set(PCANBNN_ERR_FORMAT, "%s: shard manifest: shard %zu starts at image %llu, expected %llu", src,
                         i, first, (unsigned long long)next_first);
            break;
        }
        next_first = first + im;
        pcanbnn_shard_info_t *in = &s->info[i];
        in->file = str;
        str += sprintf(str, "%s", file) + 1;
        in->path = str;
        str += sprintf(str, "%s%s%s", dir, dl && dir[dl - 1] != '/' ? "/" : "", file) + 1;
        in->first_image = first;
        in->images = im;
        in->bytes = bytes;
        in->checksum = ck;
    }
    if (!st && next_first != images)
        st = err_set(PCANBNN_ERR_FORMAT, "%s: shard manifest: the shards hold %llu images, the header says %llu", src,
                     (unsigned long long)next_first, images);
    if (!st && next_first > UINT32_MAX)
        st = err_set(PCANBNN_ERR_UNSUPPORTED, "%s: %llu images: global image ids are 32-bit", src, images);
    if (!st && next_line(&p, end, line, sizeof line))
        st = err_set(PCANBNN_ERR_FORMAT, "%s: shard manifest: unexpected line '%s'", src, line);
    if (st) {
        pcanbnn_shards_destroy(s);
        return st;
    }
    s->n = n;
    s->images = images;
    s->codec_crc = codec_crc;
    s->codec_bytes = codec_bytes;
    *out = s;
    return PCANBNN_OK;
}

PCANBNN_API pcanbnn_status_t pcanbnn_shards_open(pcanbnn_shards_t **out, const char *path)
{
    ARG_CHECK(out && path, "pcanbnn_shards_open: NULL argument");
    struct stat sb;
    char *file = NULL, *dir = NULL;
    size_t pl = strlen(path);
    if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        file = malloc(pl + sizeof MANIFEST_NAME + 1);
        dir = malloc(pl + 1);
        if (!file || !dir) {
            free(file);
            free(dir);
            return oom();
        }
        sprintf(file, "%s/%s", path, MANIFEST_NAME);
        strcpy(dir, path);
    } else {
        file = malloc(pl + 1);
        dir = malloc(pl + 2);
        if (!file || !dir) {
            free(file);
            free(dir);
            return oom();
        }
        strcpy(file, path);
        strcpy(dir, path);
        char *slash = strrchr(dir, '/');
        if (slash) *slash = '\0';
        else strcpy(dir, ".");
    }
    char *data = NULL;
    size_t size = 0;
    pcanbnn_status_t st = fio_read_file(file, &data, &size);
    if (!st) {
        st = pcanbnn_shards_open_memory(out, data, size, dir);
        if (st) err_prefix(st, "%s", file);
    }
    free(data);
    free(file);
    free(dir);
    return st;
}

PCANBNN_API void pcanbnn_shards_destroy(pcanbnn_shards_t *s)
{
    if (!s) return;
    free(s->info);
    free(s->strings);
    free(s->dir);
    free(s);
}

PCANBNN_API size_t pcanbnn_shards_count(const pcanbnn_shards_t *s) { return s ? s->n : 0; }
PCANBNN_API uint64_t pcanbnn_shards_images(const pcanbnn_shards_t *s) { return s ? s->images : 0; }
PCANBNN_API const char *pcanbnn_shards_method(const pcanbnn_shards_t *s) { return s ? s->method : ""; }

PCANBNN_API void pcanbnn_shards_codec(const pcanbnn_shards_t *s, uint32_t *crc, uint64_t *bytes)
{
    if (crc) *crc = s ? s->codec_crc : 0;
    if (bytes) *bytes = s ? s->codec_bytes : 0;
}

PCANBNN_API pcanbnn_status_t pcanbnn_shards_info(const pcanbnn_shards_t *s, size_t i, pcanbnn_shard_info_t *info)
{
    ARG_CHECK(s && info, "pcanbnn_shards_info: NULL argument");
    ARG_CHECK(i < s->n, "pcanbnn_shards_info: shard %zu, the manifest has %zu", i, s->n);
    *info = s->info[i];
    return PCANBNN_OK;
}

static void method_name(const pcanbnn_map_t *m, char *buf, size_t n)
{
    pcanbnn_method_format(m->method, map_is_binary(m) ? m->bits : m->dim, buf, n);
}

PCANBNN_API pcanbnn_status_t pcanbnn_shards_load(const pcanbnn_shards_t *s, size_t i, pcanbnn_context_t *ctx,
                                                 pcanbnn_map_t **out)
{
    ARG_CHECK(s && ctx && out, "pcanbnn_shards_load: NULL argument");
    ARG_CHECK(i < s->n, "pcanbnn_shards_load: shard %zu, the manifest has %zu", i, s->n);
    const pcanbnn_shard_info_t *in = &s->info[i];
    uint64_t size;
    uint32_t crc;
    pcanbnn_status_t st = map_file_identity(in->path, &size, &crc);
    if (st) return err_prefix(st, "shard %zu", i);
    if (size != in->bytes)
        return err_set(PCANBNN_ERR_FORMAT, "shard %zu: %s: %llu bytes, the manifest says %llu", i, in->path,
                       (unsigned long long)size, (unsigned long long)in->bytes);
    if (crc != in->checksum)
        return err_set(PCANBNN_ERR_CHECKSUM, "shard %zu: %s: checksum 0x%08x, the manifest says 0x%08x", i, in->path,
                       crc, in->checksum);
    pcanbnn_map_t *m;
    st = pcanbnn_map_load(&m, ctx, in->path);
    if (st) return err_prefix(st, "shard %zu", i);
    char method[32];
    method_name(m, method, sizeof method);
    uint32_t ccrc = m->codec_size ? fio_crc32c(0, m->codec, m->codec_size) : 0;
    if (m->n_images != in->images)
        st = err_set(PCANBNN_ERR_FORMAT, "shard %zu: %s: %u images, the manifest says %llu", i, in->path, m->n_images,
                     (unsigned long long)in->images);
    else if (strcmp(method, s->method))
        st = err_set(PCANBNN_ERR_FORMAT, "shard %zu: %s: method %s, the manifest says %s", i, in->path, method,
                     s->method);
    else if (m->codec_size != s->codec_bytes || ccrc != s->codec_crc)
        st = err_set(PCANBNN_ERR_CHECKSUM,
                     "shard %zu: %s: embedded codec (%zu bytes, CRC 0x%08x) is not the manifest's (%llu bytes, "
                     "CRC 0x%08x)",
                     i, in->path, m->codec_size, ccrc, (unsigned long long)s->codec_bytes, s->codec_crc);
    if (st) {
        pcanbnn_map_destroy(m);
        return st;
    }
    *out = m;
    return PCANBNN_OK;
}

/* ---- writing ----------------------------------------------------------------------------------------------- */

struct pcanbnn_shards_writer {
    char *dir;
    char method[32];
    uint64_t images;
    uint32_t codec_crc;
    uint64_t codec_bytes;
    size_t n, cap;
    char *lines; /* the shard lines so far */
    size_t len, lines_cap;
};

PCANBNN_API pcanbnn_status_t pcanbnn_shards_writer_open(pcanbnn_shards_writer_t **out, const char *dir)
{
    ARG_CHECK(out && dir && dir[0], "pcanbnn_shards_writer_open: NULL argument");
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return err_set(PCANBNN_ERR_IO, "%s: cannot create the folder: %s", dir, strerror(errno));
    struct stat sb;
    if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode)) return err_set(PCANBNN_ERR_IO, "%s: not a folder", dir);
    pcanbnn_shards_writer_t *w = calloc(1, sizeof *w);
    if (!w || !(w->dir = malloc(strlen(dir) + 1))) {
        free(w);
        return oom();
    }
    strcpy(w->dir, dir);
    *out = w;
    return PCANBNN_OK;
}

PCANBNN_API void pcanbnn_shards_writer_abort(pcanbnn_shards_writer_t *w)
{
    if (!w) return;
    free(w->dir);
    free(w->lines);
    free(w);
}

PCANBNN_API pcanbnn_status_t pcanbnn_shards_writer_add(pcanbnn_shards_writer_t *w, const pcanbnn_map_t *m)
{
    ARG_CHECK(w && m, "pcanbnn_shards_writer_add: NULL argument");
    char method[32];
    method_name(m, method, sizeof method);
    uint32_t ccrc = m->codec_size ? fio_crc32c(0, m->codec, m->codec_size) : 0;
    if (w->n == 0) {
        strcpy(w->method, method);
        w->codec_crc = ccrc;
        w->codec_bytes = m->codec_size;
    } else {
        ARG_CHECK(!strcmp(method, w->method), "pcanbnn_shards_writer_add: shard %zu is %s, shard 0 is %s", w->n, method,
                  w->method);
        ARG_CHECK(ccrc == w->codec_crc && m->codec_size == w->codec_bytes,
                  "pcanbnn_shards_writer_add: shard %zu has another codec than shard 0", w->n);
    }
    ARG_CHECK(w->images + m->n_images <= UINT32_MAX, "pcanbnn_shards_writer_add: more than 2^32 − 1 images");
    char file[64], *path = malloc(strlen(w->dir) + sizeof file + 2);
    if (!path) return oom();
    snprintf(file, sizeof file, "shard-%03zu.map", w->n);
    sprintf(path, "%s/%s", w->dir, file);
    pcanbnn_status_t st = map_file_save(m, path);
    uint64_t size = 0;
    uint32_t crc = 0;
    if (!st) st = map_file_identity(path, &size, &crc);
    free(path);
    if (st) return st;
    char line[256];
    int l = snprintf(line, sizeof line, "shard %zu first %llu images %u bytes %llu checksum 0x%08x file %s\n", w->n,
                     (unsigned long long)w->images, m->n_images, (unsigned long long)size, crc, file);
    if (w->len + (size_t)l + 1 > w->lines_cap) {
        size_t nc = (w->lines_cap ? w->lines_cap * 2 : 4096) + (size_t)l;
        char *p = realloc(w->lines, nc);
        if (!p) return oom();
        w->lines = p;
        w->lines_cap = nc;
    }
    memcpy(w->lines + w->len, line, (size_t)l + 1);
    w->len += (size_t)l;
    w->images += m->n_images;
    w->n++;
    return PCANBNN_OK;
}

PCANBNN_API pcanbnn_status_t pcanbnn_shards_writer_commit(pcanbnn_shards_writer_t *w)
{
    ARG_CHECK(w, "pcanbnn_shards_writer_commit: NULL argument");
    if (w->n == 0) {
        pcanbnn_shards_writer_abort(w);
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "pcanbnn_shards_writer_commit: no shard was added");
    }
    size_t cap = w->len + 512;
    char *txt = malloc(cap), *path = malloc(strlen(w->dir) + sizeof MANIFEST_NAME + 2);
    pcanbnn_status_t st = PCANBNN_OK;
    if (!txt || !path) st = oom();
    if (!st) {
        int h = snprintf(txt, cap, MANIFEST_MAGIC " %d\nmethod %s\nimages %llu\ncodec 0x%08x %llu\nshards %zu\n",
                         MANIFEST_VERSION, w->method, (unsigned long long)w->images, w->codec_crc,
                         (unsigned long long)w->codec_bytes, w->n);
        size_t len = (size_t)h;
        memcpy(txt + len, w->lines, w->len);
        len += w->len;
        len += (size_t)snprintf(txt + len, cap - len, "end 0x%08x\n", fio_crc32c(0, txt, len));
        sprintf(path, "%s/%s", w->dir, MANIFEST_NAME);
        st = fio_write_file(path, txt, len);
    }
    free(txt);
    free(path);
    pcanbnn_shards_writer_abort(w);
    return st;
}

/* ---- split ------------------------------------------------------------------------------------------------- */

static void *dup_range(const void *src, size_t bytes)
{
    void *p = malloc(bytes ? bytes : 1);
    if (p && bytes) memcpy(p, src, bytes);
    return p;
}

/* CSR offsets of images lo .. hi − 1, rebased to 0. */
static uint32_t *sub_off(const uint32_t *off, uint32_t lo, uint32_t hi)
{
    uint32_t *o = malloc(((size_t)hi - lo + 1) * sizeof *o);
    if (o)
        for (uint32_t j = lo; j <= hi; j++) o[j - lo] = off[j] - off[lo];
    return o;
}

/* A new map of images lo .. hi − 1 of m, with m's settings, library and codec (the arrays are copied as they
 * are: no vector is normalised again, no class recomputed). */
static pcanbnn_status_t map_subset(const pcanbnn_map_t *m, uint32_t lo, uint32_t hi, pcanbnn_map_t **out)
{
    pcanbnn_map_t *s;
    pcanbnn_status_t st = map_new(&s, m->ctx, m->method, map_is_binary(m) ? m->bits : m->dim);
    if (st) return st;
    free(s->off);
    free(s->name_off);
    free(s->names);
    s->off = s->name_off = NULL;
    s->names = NULL;
    s->dim = m->dim;
    s->radius = m->radius;
    s->class_size = m->class_size;
    s->library_k = m->library_k;
    s->inverted = m->inverted;
    s->n_images = hi - lo;
    size_t n_items = (size_t)m->off[hi] - m->off[lo];
    int ok = (s->off = sub_off(m->off, lo, hi)) != NULL;
    if (m->codes) ok = ok && (s->codes = dup_range(m->codes + m->off[lo], n_items * sizeof *m->codes));
    if (m->vecs) ok = ok && (s->vecs = dup_range(m->vecs + (size_t)m->off[lo] * m->dim, n_items * m->dim * 4));
    if (m->class_off) {
        ok = ok && (s->class_off = sub_off(m->class_off, lo, hi));
        ok = ok && (s->class_codes = dup_range(m->class_codes + m->class_off[lo],
                                               ((size_t)m->class_off[hi] - m->class_off[lo]) * 4));
    }
    if (m->lib) {
        ok = ok && (s->lib = dup_range(m->lib, (size_t)m->n_lib * 4));
        s->n_lib = m->n_lib;
    }
    ok = ok && (s->name_off = sub_off(m->name_off, lo, hi));
    ok = ok && (s->names = dup_range(m->names + m->name_off[lo], (size_t)m->name_off[hi] - m->name_off[lo]));
    ok = ok && (s->poses = dup_range(m->poses + lo, (size_t)(hi - lo) * sizeof *m->poses));
    if (m->codec_size) {
        ok = ok && (s->codec = dup_range(m->codec, m->codec_size));
        s->codec_size = ok ? m->codec_size : 0;
    }
    s->model = m->model;
    s->has_model = m->has_model;
    if (!ok) st = oom();
    if (!st && s->inverted && s->n_images) st = map_build_inverted(s, &s->if_off, &s->if_post);
    if (!st) st = map_refresh(s);
    if (st) {
        pcanbnn_map_destroy(s);
        return st;
    }
    *out = s;
    return PCANBNN_OK;
}

PCANBNN_API pcanbnn_status_t pcanbnn_map_split(const pcanbnn_map_t *map, size_t n_shards, const char *dir)
{
    ARG_CHECK(map && dir, "pcanbnn_map_split: NULL argument");
    ARG_CHECK(n_shards >= 1 && n_shards <= map->n_images, "pcanbnn_map_split: %zu shards for %u images", n_shards,
              map->n_images);
    pcanbnn_shards_writer_t *w;
    pcanbnn_status_t st = pcanbnn_shards_writer_open(&w, dir);
    if (st) return st;
    uint64_t n = map->n_images;
    for (size_t i = 0; i < n_shards && !st; i++) {
        uint32_t lo = (uint32_t)(i * n / n_shards), hi = (uint32_t)((i + 1) * n / n_shards);
        pcanbnn_map_t *s;
        st = map_subset(map, lo, hi, &s);
        if (st) break;
        st = pcanbnn_shards_writer_add(w, s);
        pcanbnn_map_destroy(s);
    }
    if (st) {
        pcanbnn_shards_writer_abort(w);
        return err_prefix(st, "%s: splitting the map", dir);
    }
    return pcanbnn_shards_writer_commit(w);
}
