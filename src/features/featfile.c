/* featfile.c — the feature file: per image its part boxes and one descriptor per part.
 *
 * Layout, version 1 (all integers little-endian; sections start on 64-byte boundaries so that a memory map
 * gives aligned float rows):
 *
 *   offset 0, 192 bytes: header
 *     0   char[8]  magic "PCNBFEAT"
 *     8   u32      format version (1)
 *     12  u32      header size (192)
 *     16  u32      n_images
 *     20  u32      dim (descriptor length)
 *     24  u64      n_parts (= off[n_images])
 *     32  u64      file size
 *     40  6 × {u64 offset, u64 size, u32 crc32c, u32 zero}: section table (24 bytes each, 144 bytes)
 *     184 u32      zero
 *     188 u32      CRC-32C of bytes 0 .. 187
 *   sections, in this order:
 *     0 offsets     u32 × (n_images + 1), off[0] = 0, non-decreasing
 *     1 boxes       i32 × n_parts × 4 (x, y, w, h)
 *     2 descriptors f32 × n_parts × dim, row-major
 *     3 names       n_images NUL-terminated strings, back to back
 *     4 model       one NUL-terminated string
 *     5 proposer    one NUL-terminated string
 *   zero padding between sections; the file ends right after section 5.
 *
 * Each section has its own checksum so that a damaged file names the damaged part. */
#include "features/featset.h"

#include <inttypes.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>

#include "core/error.h"
#include "core/bytes.h"

#define FEAT_MAGIC "PCNBFEAT"
#define FEAT_VERSION 1u
#define FEAT_HEADER 192u
#define FEAT_ALIGN 64u
#define FEAT_NSEC 6

static const char *const sec_name[FEAT_NSEC] = {"offsets", "boxes", "descriptors", "names", "model", "proposer"};

static uint64_t align_up(uint64_t x) { return (x + FEAT_ALIGN - 1) / FEAT_ALIGN * FEAT_ALIGN; }

pcanbnn_status_t featset_alloc(feat_set_t *fs, uint32_t n_images, uint32_t total_parts, uint32_t dim)
{
    ARG_CHECK(fs, "featset_alloc: fs is NULL");
    ARG_CHECK(dim >= 1, "featset_alloc: dim must be >= 1");
    memset(fs, 0, sizeof *fs);
    size_t P = total_parts;
    if ((uint64_t)P * dim > SIZE_MAX / sizeof(float))
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "featset_alloc: %u parts x %u floats is too large", total_parts,
                       dim);
    fs->off = calloc((size_t)n_images + 1, sizeof *fs->off);
    fs->boxes = calloc(P ? P * 4 : 1, sizeof *fs->boxes);
    fs->desc = calloc(P ? P * dim : 1, sizeof *fs->desc);
    fs->names = calloc(n_images ? n_images : 1, sizeof *fs->names);
    if (!fs->off || !fs->boxes || !fs->desc || !fs->names) {
        featset_free(fs);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "featset_alloc: out of memory (%u images, %u parts, dim %u)",
                       n_images, total_parts, dim);
    }
    fs->n_images = n_images;
    fs->dim = dim;
    /* off stays all zero except the end: the caller fills it; off[n] = total is what the file will check */
    fs->off[n_images] = total_parts;
    return PCANBNN_OK;
}

void featset_free(feat_set_t *fs)
{
    if (!fs) return;
    if (fs->mapped) {
        /* arrays and strings point into the map; only the names table is ours */
        free(fs->names);
        fio_map_close(&fs->map);
    } else {
        if (fs->names)
            for (uint32_t i = 0; i < fs->n_images; i++) free(fs->names[i]);
        free(fs->names);
        free(fs->off);
        free(fs->boxes);
        free(fs->desc);
        free(fs->model);
        free(fs->proposer);
    }
    memset(fs, 0, sizeof *fs);
}

/* ---- writing ---------------------------------------------------------------------------------------- */

typedef struct sec {
    const void *data; /* NULL for the string sections, which are streamed */
    uint64_t size;
    uint32_t crc;
} sec_t;

static const char *str_or_empty(const char *s) { return s ? s : ""; }

static pcanbnn_status_t write_pad(fio_writer_t *w, uint64_t to)
{
    static const uint8_t zeros[FEAT_ALIGN];
    while (fio_writer_offset(w) < to) {
        uint64_t k = to - fio_writer_offset(w);
        if (k > FEAT_ALIGN) k = FEAT_ALIGN;
        pcanbnn_status_t st = fio_writer_write(w, zeros, (size_t)k);
        if (st) return st;
    }
    return PCANBNN_OK;
}

pcanbnn_status_t featfile_write(const char *path, const feat_set_t *fs)
{
    ARG_CHECK(path && fs, "featfile_write: NULL argument");
    ARG_CHECK(fs->off && fs->boxes && fs->desc, "featfile_write: %s: feature set has no arrays", path);
    ARG_CHECK(fs->dim >= 1, "featfile_write: %s: dim is 0", path);
    if (!host_is_little_endian())
        return err_set(PCANBNN_ERR_UNSUPPORTED, "featfile_write: %s: big-endian hosts are not supported", path);
    if (fs->off[0] != 0)
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "featfile_write: %s: off[0] = %u, expected 0", path,
                       fs->off[0]);
    for (uint32_t i = 0; i < fs->n_images; i++)
        if (fs->off[i + 1] < fs->off[i])
            return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "featfile_write: %s: off[%u] = %u < off[%u] = %u", path,
                           i + 1, fs->off[i + 1], i, fs->off[i]);
    uint64_t P = fs->off[fs->n_images];

    sec_t s[FEAT_NSEC];
    s[0].data = fs->off;
    s[0].size = ((uint64_t)fs->n_images + 1) * 4;
    s[1].data = fs->boxes;
    s[1].size = P * 16;
    s[2].data = fs->desc;
    s[2].size = P * fs->dim * 4;
    for (int k = 0; k < 3; k++) s[k].crc = fio_crc32c(0, s[k].data, (size_t)s[k].size);
    s[3].data = NULL;
    s[3].size = 0;
    s[3].crc = 0;
    for (uint32_t i = 0; i < fs->n_images; i++) {
        const char *nm = str_or_empty(fs->names ? fs->names[i] : NULL);
        size_t len = strlen(nm) + 1;
        s[3].crc = fio_crc32c(s[3].crc, nm, len);
        s[3].size += len;
    }
    const char *model = str_or_empty(fs->model), *prop = str_or_empty(fs->proposer);
    s[4].data = model;
    s[4].size = strlen(model) + 1;
    s[4].crc = fio_crc32c(0, model, (size_t)s[4].size);
    s[5].data = prop;
    s[5].size = strlen(prop) + 1;
    s[5].crc = fio_crc32c(0, prop, (size_t)s[5].size);

    uint64_t offs[FEAT_NSEC], pos = FEAT_HEADER;
    for (int k = 0; k < FEAT_NSEC; k++) {
        pos = align_up(pos);
        offs[k] = pos;
        pos += s[k].size;
    }
    uint64_t file_size = pos;

    uint8_t hdr[FEAT_HEADER];
    memset(hdr, 0, sizeof hdr);
    memcpy(hdr, FEAT_MAGIC, 8);
    put_u32(hdr + 8, FEAT_VERSION);
    put_u32(hdr + 12, FEAT_HEADER);
    put_u32(hdr + 16, fs->n_images);
    put_u32(hdr + 20, fs->dim);
    put_u64(hdr + 24, P);
    put_u64(hdr + 32, file_size);
    for (int k = 0; k < FEAT_NSEC; k++) {
        uint8_t *e = hdr + 40 + 24 * k;
        put_u64(e, offs[k]);
        put_u64(e + 8, s[k].size);
        put_u32(e + 16, s[k].crc);
    }
    put_u32(hdr + 188, fio_crc32c(0, hdr, 188));

    fio_writer_t *w = NULL;
    pcanbnn_status_t st = fio_writer_open(&w, path);
    if (st) return st;
    st = fio_writer_write(w, hdr, sizeof hdr);
    for (int k = 0; k < FEAT_NSEC && !st; k++) {
        st = write_pad(w, offs[k]);
        if (st) break;
        if (k == 3) {
            for (uint32_t i = 0; i < fs->n_images && !st; i++) {
                const char *nm = str_or_empty(fs->names ? fs->names[i] : NULL);
                st = fio_writer_write(w, nm, strlen(nm) + 1);
            }
        } else {
            st = fio_writer_write(w, s[k].data, (size_t)s[k].size);
        }
    }
    if (st) {
        fio_writer_abort(w);
        return st;
    }
    return fio_writer_commit(w);
}

/* ---- reading ---------------------------------------------------------------------------------------- */

pcanbnn_status_t featfile_open(const char *path, feat_set_t *out)
{
    ARG_CHECK(path && out, "featfile_open: NULL argument");
    if (!host_is_little_endian())
        return err_set(PCANBNN_ERR_UNSUPPORTED, "%s: big-endian hosts cannot map feature files", path);
    fio_map_t m;
    pcanbnn_status_t st = fio_map_open(&m, path);
    if (st) return st;
    const uint8_t *d = m.data;
    size_t size = m.size;
/* the message reads the mapping (header fields, offsets): format it first, unmap after */
#define FAIL(code, ...)                                        \
    do {                                                       \
        pcanbnn_status_t fail_st_ = err_set(code, __VA_ARGS__); \
        fio_map_close(&m);                                     \
        return fail_st_;                                       \
    } while (0)

    if (size < 12 || memcmp(d, FEAT_MAGIC, 8) != 0)
        FAIL(PCANBNN_ERR_FORMAT, "%s: not a pcanbnn feature file (bad magic)", path);
    uint32_t version = get_u32(d + 8);
    if (version != FEAT_VERSION)
        FAIL(PCANBNN_ERR_VERSION, "%s: feature file format version %u is not supported (this build reads %u)", path,
             version, FEAT_VERSION);
    if (size < FEAT_HEADER)
        FAIL(PCANBNN_ERR_FORMAT, "%s: truncated: %zu bytes, shorter than the %u-byte header", path, size,
             FEAT_HEADER);
    if (get_u32(d + 188) != fio_crc32c(0, d, 188))
        FAIL(PCANBNN_ERR_CHECKSUM, "%s: checksum mismatch in the header", path);
    if (get_u32(d + 12) != FEAT_HEADER)
        FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'header_size' = %u, expected %u", path, get_u32(d + 12),
             FEAT_HEADER);
    uint32_t n_images = get_u32(d + 16), dim = get_u32(d + 20);
    uint64_t P = get_u64(d + 24), fsize = get_u64(d + 32);
    if (fsize != size)
        FAIL(PCANBNN_ERR_FORMAT, "%s: %s: header says %" PRIu64 " bytes, file has %zu", path,
             size < fsize ? "truncated" : "trailing bytes", fsize, size);
    if (dim == 0) FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'dim' is 0", path);
    if (P > UINT32_MAX) FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'n_parts' = %" PRIu64 " is too large", path, P);
    uint64_t want[FEAT_NSEC] = {((uint64_t)n_images + 1) * 4, P * 16, P * (uint64_t)dim * 4, 0, 0, 0};
    uint64_t soff[FEAT_NSEC], ssize[FEAT_NSEC];
    uint64_t prev_end = FEAT_HEADER;
    for (int k = 0; k < FEAT_NSEC; k++) {
        const uint8_t *e = d + 40 + 24 * k;
        soff[k] = get_u64(e);
        ssize[k] = get_u64(e + 8);
        if (soff[k] % FEAT_ALIGN || soff[k] < prev_end || soff[k] - prev_end >= FEAT_ALIGN || soff[k] > size ||
            ssize[k] > size - soff[k])
            FAIL(PCANBNN_ERR_FORMAT, "%s: section %d (%s): offset %" PRIu64 " size %" PRIu64 " outside the file",
                 path, k, sec_name[k], soff[k], ssize[k]);
        if (k < 3 && ssize[k] != want[k])
            FAIL(PCANBNN_ERR_FORMAT, "%s: section %d (%s): size %" PRIu64 ", expected %" PRIu64 " for the shape",
                 path, k, sec_name[k], ssize[k], want[k]);
        if (k >= 4 && ssize[k] == 0)
            FAIL(PCANBNN_ERR_FORMAT, "%s: section %d (%s) is empty", path, k, sec_name[k]);
        for (uint64_t q = prev_end; q < soff[k]; q++)
            if (d[q] != 0)
                FAIL(PCANBNN_ERR_FORMAT, "%s: non-zero padding byte at offset %" PRIu64 " before section %d (%s)",
                     path, q, k, sec_name[k]);
        if (fio_crc32c(0, d + soff[k], (size_t)ssize[k]) != get_u32(e + 16))
            FAIL(PCANBNN_ERR_CHECKSUM, "%s: checksum mismatch in section %d (%s)", path, k, sec_name[k]);
        prev_end = soff[k] + ssize[k];
    }
    if (prev_end != size) FAIL(PCANBNN_ERR_FORMAT, "%s: %zu bytes after the last section", path, size - prev_end);

    const uint32_t *off = (const uint32_t *)(d + soff[0]);
    if (off[0] != 0) FAIL(PCANBNN_ERR_FORMAT, "%s: offsets: off[0] = %u, expected 0", path, off[0]);
    for (uint32_t i = 0; i < n_images; i++)
        if (off[i + 1] < off[i])
            FAIL(PCANBNN_ERR_FORMAT, "%s: offsets: off[%u] = %u < off[%u] = %u", path, i + 1, off[i + 1], i, off[i]);
    if (off[n_images] != P)
        FAIL(PCANBNN_ERR_FORMAT, "%s: offsets: off[%u] = %u, header says %" PRIu64 " parts", path, n_images,
             off[n_images], P);
    for (int k = 4; k < FEAT_NSEC; k++)
        if (ssize[k] == 0 || d[soff[k] + ssize[k] - 1] != 0 || memchr(d + soff[k], 0, (size_t)ssize[k]) !=
                                                                   d + soff[k] + ssize[k] - 1)
            FAIL(PCANBNN_ERR_FORMAT, "%s: section %d (%s): not one NUL-terminated string", path, k, sec_name[k]);

    {
        const float *desc = (const float *)(d + soff[2]);
        for (uint64_t i = 0; i < P * (uint64_t)dim; i++)
            if (!isfinite(desc[i]))
                FAIL(PCANBNN_ERR_FORMAT, "%s: descriptor of part %" PRIu64 ", dimension %" PRIu64 " is not finite",
                     path, i / dim, i % dim);
    }
    char **names = calloc(n_images ? n_images : 1, sizeof *names);
    if (!names) FAIL(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory for %u names", path, n_images);
    const char *p = (const char *)(d + soff[3]), *end = p + ssize[3];
    for (uint32_t i = 0; i < n_images; i++) {
        const char *z = p < end ? memchr(p, 0, (size_t)(end - p)) : NULL;
        if (!z) {
            free(names);
            FAIL(PCANBNN_ERR_FORMAT, "%s: section 3 (names): image %u has no NUL-terminated name", path, i);
        }
        names[i] = (char *)p;
        p = z + 1;
    }
    if (p != end) {
        free(names);
        FAIL(PCANBNN_ERR_FORMAT, "%s: section 3 (names): %td bytes after the last of %u names", path, end - p,
             n_images);
    }
#undef FAIL
    memset(out, 0, sizeof *out);
    out->n_images = n_images;
    out->dim = dim;
    /* the map is read-only: these casts only satisfy the shared struct, nothing writes through them */
    out->off = (uint32_t *)(uintptr_t)off;
    out->boxes = (int32_t *)(uintptr_t)(d + soff[1]);
    out->desc = (float *)(uintptr_t)(d + soff[2]);
    out->names = names;
    out->model = (char *)(uintptr_t)(d + soff[4]);
    out->proposer = (char *)(uintptr_t)(d + soff[5]);
    out->map = m;
    out->mapped = 1;
    return PCANBNN_OK;
}

/* ---- public accessors (pcanbnn.h, section features) ---------------------------------------------------- */

struct pcanbnn_features {
    feat_set_t fs;
};

PCANBNN_API pcanbnn_status_t pcanbnn_features_open(pcanbnn_features_t **out, const char *path)
{
    ARG_CHECK(out, "pcanbnn_features_open: out is NULL");
    ARG_CHECK(path, "pcanbnn_features_open: path is NULL");
    pcanbnn_features_t *f = calloc(1, sizeof *f);
    if (!f) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    pcanbnn_status_t st = featfile_open(path, &f->fs);
    if (st) {
        free(f);
        return st;
    }
    *out = f;
    return PCANBNN_OK;
}

PCANBNN_API void pcanbnn_features_destroy(pcanbnn_features_t *feats)
{
    if (!feats) return;
    featset_free(&feats->fs);
    free(feats);
}

PCANBNN_API void pcanbnn_features_info(const pcanbnn_features_t *feats, size_t *n_images, size_t *n_parts,
                                       size_t *dim)
{
    if (n_images) *n_images = feats ? feats->fs.n_images : 0;
    if (n_parts) *n_parts = feats ? feats->fs.off[feats->fs.n_images] : 0;
    if (dim) *dim = feats ? feats->fs.dim : 0;
}

PCANBNN_API const uint32_t *pcanbnn_features_offsets(const pcanbnn_features_t *feats)
{
    return feats ? feats->fs.off : NULL;
}

PCANBNN_API const int32_t *pcanbnn_features_boxes(const pcanbnn_features_t *feats)
{
    return feats ? feats->fs.boxes : NULL;
}

PCANBNN_API const float *pcanbnn_features_descriptors(const pcanbnn_features_t *feats)
{
    return feats ? feats->fs.desc : NULL;
}

PCANBNN_API pcanbnn_status_t pcanbnn_features_read(const pcanbnn_features_t *feats, float *out, size_t first,
                                                   size_t count)
{
    ARG_CHECK(feats, "pcanbnn_features_read: feats is NULL");
    ARG_CHECK(out || count == 0, "pcanbnn_features_read: out is NULL");
    size_t P = feats->fs.off[feats->fs.n_images];
    ARG_CHECK(first <= P && count <= P - first, "pcanbnn_features_read: parts %zu..%zu outside 0..%zu", first,
              first + count, P);
    if (count) memcpy(out, feats->fs.desc + first * feats->fs.dim, count * feats->fs.dim * sizeof(float));
    return PCANBNN_OK;
}

PCANBNN_API const char *pcanbnn_features_image_name(const pcanbnn_features_t *feats, size_t i)
{
    return feats && i < feats->fs.n_images ? feats->fs.names[i] : NULL;
}

PCANBNN_API const char *pcanbnn_features_model(const pcanbnn_features_t *feats)
{
    return feats ? feats->fs.model : NULL;
}

PCANBNN_API const char *pcanbnn_features_proposer(const pcanbnn_features_t *feats)
{
    return feats ? feats->fs.proposer : NULL;
}
