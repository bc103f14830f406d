/* codec.c — save, load and run a PCA + binary-code codec (docs/algorithms.md §2.2, §2.3). Training (PCA with Eigen,
 * ITQ) is in the full library: train/codec_train.c. A codec is complete when load or training returns it (its
 * projector included, codec_ready) and never changes afterwards, so encode/project may run on many threads. */
#include "encode/codec.h"

#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "core/bytes.h"
#include "core/fileio.h"
#include "encode/binarize.h"

#define CODEC_MAGIC "PCNBCODC"
#define CODEC_VERSION 1u
#define CODEC_HEADER 128u

pcanbnn_codec_t *codec_new(pcanbnn_context_t *ctx, uint32_t D, uint32_t d, uint32_t bits, uint32_t d_prime)
{
    pcanbnn_codec_t *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->ctx = ctx;
    c->D = D;
    c->d = d;
    c->bits = bits;
    c->d_prime = d_prime;
    c->mean = malloc((size_t)D * sizeof *c->mean);
    c->W = malloc((size_t)D * d * sizeof *c->W);
    c->R = malloc((size_t)d_prime * bits * sizeof *c->R);
    c->lambda = malloc((size_t)d * sizeof *c->lambda);
    if (!c->mean || !c->W || !c->R || !c->lambda) {
        pcanbnn_codec_destroy(c);
        return NULL;
    }
    return c;
}

PCANBNN_API void pcanbnn_codec_destroy(pcanbnn_codec_t *codec)
{
    if (!codec) return;
    pcanbnn_projector_destroy(codec->proj);
    free(codec->mean);
    free(codec->W);
    free(codec->R);
    free(codec->lambda);
    free(codec);
}

size_t codec_file_size(const pcanbnn_codec_t *c)
{
    return CODEC_HEADER + (size_t)c->D * 4 + (size_t)c->D * c->d * 4 + (size_t)c->d_prime * c->bits * 4 +
           (size_t)c->d * 8;
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_save(const pcanbnn_codec_t *codec, const char *path)
{
    ARG_CHECK(codec, "pcanbnn_codec_save: codec is NULL");
    ARG_CHECK(path, "pcanbnn_codec_save: path is NULL");
    if (!host_is_little_endian())
        return err_set(PCANBNN_ERR_UNSUPPORTED, "%s: big-endian hosts are not supported", path);
    const pcanbnn_codec_t *c = codec;
    const void *part[4] = {c->mean, c->W, c->R, c->lambda};
    size_t len[4] = {(size_t)c->D * 4, (size_t)c->D * c->d * 4, (size_t)c->d_prime * c->bits * 4, (size_t)c->d * 8};
    uint32_t crc = 0;
    for (int k = 0; k < 4; k++) crc = fio_crc32c(crc, part[k], len[k]);
    uint8_t h[CODEC_HEADER];
    memset(h, 0, sizeof h);
    memcpy(h, CODEC_MAGIC, 8);
    put_u32(h + 8, CODEC_VERSION);
    put_u32(h + 12, CODEC_HEADER);
    put_u32(h + 16, c->D);
    put_u32(h + 20, c->d);
    put_u32(h + 24, c->bits);
    put_u32(h + 28, c->d_prime);
    put_u32(h + 32, (uint32_t)c->binarizer);
    put_u32(h + 36, c->flags);
    put_u64(h + 40, c->seed);
    put_u32(h + 48, c->itq_iters);
    put_u64(h + 56, c->n_train);
    uint64_t tv;
    memcpy(&tv, &c->total_var, 8);
    put_u64(h + 64, tv);
    put_u64(h + 72, codec_file_size(c));
    put_u32(h + 80, crc);
    put_u32(h + 124, fio_crc32c(0, h, 124));
    fio_writer_t *w = NULL;
    pcanbnn_status_t st = fio_writer_open(&w, path);
    if (st) return st;
    st = fio_writer_write(w, h, sizeof h);
    for (int k = 0; k < 4 && !st; k++) st = fio_writer_write(w, part[k], len[k]);
    if (st) {
        fio_writer_abort(w);
        return st;
    }
    return fio_writer_commit(w);
}

static int all_finite_f(const float *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* Parse and validate a codec file's bytes; `path` names the source in messages. */
static pcanbnn_status_t codec_parse(pcanbnn_codec_t **out, pcanbnn_context_t *ctx, const char *path,
                                    const void *data, size_t size)
{
    if (!host_is_little_endian())
        return err_set(PCANBNN_ERR_UNSUPPORTED, "%s: big-endian hosts are not supported", path);
    pcanbnn_status_t st = PCANBNN_OK;
    const uint8_t *h = (const uint8_t *)data;
    pcanbnn_codec_t *c = NULL;
#define FAIL(code, ...)                        \
    do {                                       \
        st = err_set(code, __VA_ARGS__);       \
        goto fail;                             \
    } while (0)
    if (size < 12 || memcmp(h, CODEC_MAGIC, 8) != 0)
        FAIL(PCANBNN_ERR_FORMAT, "%s: not a pcanbnn codec file (bad magic)", path);
    if (get_u32(h + 8) != CODEC_VERSION)
        FAIL(PCANBNN_ERR_VERSION, "%s: codec file format version %u is not supported (this build reads %u)", path,
             get_u32(h + 8), CODEC_VERSION);
    if (size < CODEC_HEADER)
        FAIL(PCANBNN_ERR_FORMAT, "%s: truncated: %zu bytes, shorter than the %u-byte header", path, size,
             CODEC_HEADER);
    if (get_u32(h + 124) != fio_crc32c(0, h, 124)) FAIL(PCANBNN_ERR_CHECKSUM, "%s: checksum mismatch in the header", path);
    if (get_u32(h + 12) != CODEC_HEADER)
        FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'header_size' = %u, expected %u", path, get_u32(h + 12),
             CODEC_HEADER);
    uint32_t D = get_u32(h + 16), d = get_u32(h + 20), bits = get_u32(h + 24), dp = get_u32(h + 28);
    uint32_t kind = get_u32(h + 32), flags = get_u32(h + 36);
    if (D == 0) FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'D' is 0", path);
    if (d == 0 || d > D) FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'd' = %u, must be 1..D (D = %u)", path, d, D);
    if (bits < 1 || bits > 64) FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'bits' = %u, must be 1..64", path, bits);
    if (!pcanbnn_binarizer_name((pcanbnn_binarizer_t)kind))
        FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'binarizer' = %u is unknown", path, kind);
    if (dp != enc_binarizer_rows((pcanbnn_binarizer_t)kind, d, bits))
        FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'd_prime' = %u does not fit binarizer %s with d = %u, bits = %u",
             path, dp, pcanbnn_binarizer_name((pcanbnn_binarizer_t)kind), d, bits);
    if (flags & ~(PCANBNN_PROJECT_L2_BEFORE | PCANBNN_PROJECT_L2_AFTER))
        FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'flags' = 0x%x has unknown bits", path, flags);
    /* the expected size in checked 64-bit arithmetic: D * d alone can reach 2^64 */
    uint64_t want = 0, t = 0;
    int wrap = __builtin_mul_overflow((uint64_t)D, (uint64_t)d, &t) || __builtin_mul_overflow(t, (uint64_t)4, &t);
    want = CODEC_HEADER + (uint64_t)D * 4 + (uint64_t)dp * bits * 4 + (uint64_t)d * 8; /* < 2^40 */
    wrap = wrap || __builtin_add_overflow(want, t, &want);
    if (wrap || want > (uint64_t)FIO_READ_MAX)
        FAIL(PCANBNN_ERR_FORMAT, "%s: header fields D = %u, d = %u: the shape needs more than the %zu bytes a codec "
             "may have", path, D, d, FIO_READ_MAX);
    if (get_u64(h + 72) != want)
        FAIL(PCANBNN_ERR_FORMAT, "%s: header field 'file_size' = %" PRIu64 ", the shape needs %" PRIu64, path,
             get_u64(h + 72), want);
    if (size != want)
        FAIL(PCANBNN_ERR_FORMAT, "%s: %s: the header says %" PRIu64 " bytes, file has %zu", path,
             size < want ? "truncated" : "trailing bytes", want, size);
    if (get_u32(h + 80) != fio_crc32c(0, h + CODEC_HEADER, size - CODEC_HEADER))
        FAIL(PCANBNN_ERR_CHECKSUM, "%s: checksum mismatch in the payload (mean, projection, rotation)", path);
    c = codec_new(ctx, D, d, bits, dp);
    if (!c) FAIL(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    const uint8_t *p = h + CODEC_HEADER;
    memcpy(c->mean, p, (size_t)D * 4);
    p += (size_t)D * 4;
    memcpy(c->W, p, (size_t)D * d * 4);
    p += (size_t)D * d * 4;
    memcpy(c->R, p, (size_t)dp * bits * 4);
    p += (size_t)dp * bits * 4;
    memcpy(c->lambda, p, (size_t)d * 8);
    if (!all_finite_f(c->mean, D) || !all_finite_f(c->W, (size_t)D * d) || !all_finite_f(c->R, (size_t)dp * bits))
        FAIL(PCANBNN_ERR_FORMAT, "%s: the payload has NaN or infinite values", path);
    c->binarizer = (pcanbnn_binarizer_t)kind;
    c->flags = flags;
    c->seed = get_u64(h + 40);
    c->itq_iters = get_u32(h + 48);
    c->n_train = get_u64(h + 56);
    uint64_t tv = get_u64(h + 64);
    memcpy(&c->total_var, &tv, 8);
    st = codec_ready(c);
    if (st) goto fail;
#undef FAIL
    *out = c;
    return PCANBNN_OK;
fail:
    pcanbnn_codec_destroy(c);
    return st;
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_load(pcanbnn_codec_t **out, pcanbnn_context_t *ctx, const char *path)
{
    ARG_CHECK(out, "pcanbnn_codec_load: out is NULL");
    ARG_CHECK(ctx, "pcanbnn_codec_load: ctx is NULL");
    ARG_CHECK(path, "pcanbnn_codec_load: path is NULL");
    char *buf = NULL;
    size_t size = 0;
    pcanbnn_status_t st = fio_read_file(path, &buf, &size);
    if (st) return st;
    st = codec_parse(out, ctx, path, buf, size);
    free(buf);
    return st;
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_load_memory(pcanbnn_codec_t **out, pcanbnn_context_t *ctx,
                                                       const void *data, size_t size)
{
    ARG_CHECK(out, "pcanbnn_codec_load_memory: out is NULL");
    ARG_CHECK(ctx, "pcanbnn_codec_load_memory: ctx is NULL");
    ARG_CHECK(data || size == 0, "pcanbnn_codec_load_memory: data is NULL");
    return codec_parse(out, ctx, "codec (in memory)", data, size);
}

PCANBNN_API void pcanbnn_codec_info(const pcanbnn_codec_t *codec, size_t *D, size_t *pca_dims, unsigned *bits,
                                    pcanbnn_binarizer_t *binarizer, unsigned *flags)
{
    if (D) *D = codec ? codec->D : 0;
    if (pca_dims) *pca_dims = codec ? codec->d : 0;
    if (bits) *bits = codec ? codec->bits : 0;
    if (binarizer) *binarizer = codec ? codec->binarizer : PCANBNN_BINARIZER_ITQ;
    if (flags) *flags = codec ? codec->flags : 0;
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_eigenvalues(const pcanbnn_codec_t *codec, double *out, size_t count)
{
    ARG_CHECK(codec, "pcanbnn_codec_eigenvalues: codec is NULL");
    ARG_CHECK(out || count == 0, "pcanbnn_codec_eigenvalues: out is NULL");
    size_t k = count < codec->d ? count : codec->d;
    memcpy(out, codec->lambda, k * sizeof *out);
    return PCANBNN_OK;
}

pcanbnn_status_t codec_ready(pcanbnn_codec_t *c)
{
    if (c->proj) return PCANBNN_OK;
    pcanbnn_status_t st =
        pcanbnn_projector_create(&c->proj, c->ctx, c->mean, c->W, c->D, c->d, c->R, c->d_prime, c->bits, c->flags);
    return st ? err_prefix(st, "codec") : st;
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_encode(const pcanbnn_codec_t *codec, void *codes, const float *X,
                                                  size_t n)
{
    ARG_CHECK(codec, "pcanbnn_codec_encode: codec is NULL");
    ARG_CHECK((codes && X) || n == 0, "pcanbnn_codec_encode: NULL codes or X");
    if (n == 0) return PCANBNN_OK;
    return pcanbnn_projector_encode(codec->proj, codes, X, n);
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_project(const pcanbnn_codec_t *codec, float *Z, const float *X,
                                                   size_t n)
{
    ARG_CHECK(codec, "pcanbnn_codec_project: codec is NULL");
    ARG_CHECK((Z && X) || n == 0, "pcanbnn_codec_project: NULL Z or X");
    if (n == 0) return PCANBNN_OK;
    return pcanbnn_projector_project(codec->proj, Z, X, n);
}

PCANBNN_API void pcanbnn_codec_training(const pcanbnn_codec_t *codec, double *variance_kept, uint64_t *n_train)
{
    if (variance_kept) {
        double kept = 0;
        if (codec)
            for (uint32_t j = 0; j < codec->d; j++) kept += codec->lambda[j];
        double f = codec && codec->total_var > 0 ? kept / codec->total_var : 0.0;
        *variance_kept = f < 0 ? 0 : f > 1 ? 1 : f;
    }
    if (n_train) *n_train = codec ? codec->n_train : 0;
}
