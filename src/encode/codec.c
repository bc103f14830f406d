/* codec.c — train, save, load and run a PCA + binary-code codec (ALGORITHMS.md §2.2, §2.3). */
#include "encode/codec.h"

#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "core/bytes.h"
#include "core/fileio.h"
#include "encode/binarize.h"
#include "linalg/pca.h"

#define CODEC_MAGIC "PCNBCODC"
#define CODEC_VERSION 1u
#define CODEC_HEADER 128u

static pcanbnn_codec_t *codec_new(pcanbnn_context_t *ctx, uint32_t D, uint32_t d, uint32_t bits, uint32_t d_prime)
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

/* The binariser's rotation R (rows × bits) from the training projections Z (n × d). */
static pcanbnn_status_t train_rotation(const char *fn, pcanbnn_binarizer_t binarizer, const double *Z, size_t n,
                                       size_t d, unsigned bits, uint64_t seed, double *R, size_t rows)
{
    size_t dp = 0;
    pcanbnn_status_t st = enc_binarizer_train(binarizer, Z, n, d, bits, seed, R, &dp);
    if (!st && dp != rows) st = err_set(PCANBNN_ERR_INTERNAL, "%s: binarizer rows %zu != %zu", fn, dp, rows);
    return st;
}

/* The binariser part of a trained codec: its rotation (rows × bits doubles) and settings. */
static void codec_set_binarizer(pcanbnn_codec_t *c, const double *R, pcanbnn_binarizer_t binarizer, unsigned flags,
                                uint64_t seed, uint64_t n_train, double total_var)
{
    for (size_t i = 0; i < (size_t)c->d_prime * c->bits; i++) c->R[i] = (float)R[i];
    c->binarizer = binarizer;
    c->flags = flags;
    c->seed = seed;
    c->itq_iters = binarizer == PCANBNN_BINARIZER_ITQ ? ENC_ITQ_ITERS : 0;
    c->n_train = n_train;
    c->total_var = total_var;
}

/* Hand over c (or free it on failure). */
static pcanbnn_status_t codec_finish(pcanbnn_status_t st, pcanbnn_codec_t *c, pcanbnn_codec_t **out)
{
    if (st) {
        pcanbnn_codec_destroy(c);
        return st;
    }
    *out = c;
    return PCANBNN_OK;
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_train(pcanbnn_codec_t **out, pcanbnn_context_t *ctx, const float *X,
                                                 size_t n, size_t D, size_t pca_dims, unsigned bits,
                                                 pcanbnn_binarizer_t binarizer, uint64_t seed, unsigned flags)
{
    ARG_CHECK(out, "pcanbnn_codec_train: out is NULL");
    ARG_CHECK(ctx, "pcanbnn_codec_train: ctx is NULL");
    ARG_CHECK(X, "pcanbnn_codec_train: X is NULL");
    ARG_CHECK(n >= 2, "pcanbnn_codec_train: need at least 2 training rows, got %zu", n);
    ARG_CHECK(D >= 1 && D <= UINT32_MAX, "pcanbnn_codec_train: D = %zu out of range", D);
    ARG_CHECK(pca_dims >= 1 && pca_dims <= D, "pcanbnn_codec_train: pca_dims = %zu, must be 1..D (D = %zu)", pca_dims,
              D);
    ARG_CHECK(bits >= 1 && bits <= 64, "pcanbnn_codec_train: bits = %u, must be 1..64", bits);
    ARG_CHECK(pcanbnn_binarizer_name(binarizer), "pcanbnn_codec_train: unknown binarizer %d", (int)binarizer);
    ARG_CHECK((flags & ~(PCANBNN_PROJECT_L2_BEFORE | PCANBNN_PROJECT_L2_AFTER)) == 0,
              "pcanbnn_codec_train: unknown flags 0x%x", flags);
    size_t rows = enc_binarizer_rows(binarizer, pca_dims, bits);
    ARG_CHECK(rows > 0, "pcanbnn_codec_train: binarizer '%s' needs bits <= pca_dims (bits = %u, pca_dims = %zu)",
              pcanbnn_binarizer_name(binarizer), bits, pca_dims);

    const size_t d = pca_dims;
    double *mean = malloc(D * sizeof *mean), *W = malloc(D * d * sizeof *W), *lam = malloc(d * sizeof *lam);
    double *Z = binarizer == PCANBNN_BINARIZER_ITQ ? malloc(n * d * sizeof *Z) : NULL;
    double *R = malloc(rows * bits * sizeof *R);
    pcanbnn_codec_t *c = codec_new(ctx, (uint32_t)D, (uint32_t)d, bits, (uint32_t)rows);
    pcanbnn_status_t st = PCANBNN_OK;
    double total = 0;
    if (!mean || !W || !lam || !R || !c || (binarizer == PCANBNN_BINARIZER_ITQ && !Z)) {
        st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "pcanbnn_codec_train: out of memory (n = %zu, D = %zu)", n, D);
        goto done;
    }
    st = pca_train(X, n, D, d, (flags & PCANBNN_PROJECT_L2_BEFORE) != 0, mean, W, lam, NULL, &total, Z);
    if (st) goto done;
    st = train_rotation("pcanbnn_codec_train", binarizer, Z, n, d, bits, seed, R, rows);
    if (st) goto done;
    for (size_t i = 0; i < D; i++) c->mean[i] = (float)mean[i];
    for (size_t i = 0; i < D * d; i++) c->W[i] = (float)W[i];
    memcpy(c->lambda, lam, d * sizeof *lam);
    codec_set_binarizer(c, R, binarizer, flags, seed, n, total);
done:
    free(mean);
    free(W);
    free(lam);
    free(Z);
    free(R);
    return codec_finish(st, c, out);
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_derive(pcanbnn_codec_t **out, const pcanbnn_codec_t *base, const float *X,
                                                  size_t n, size_t pca_dims, unsigned bits,
                                                  pcanbnn_binarizer_t binarizer, uint64_t seed)
{
    ARG_CHECK(out, "pcanbnn_codec_derive: out is NULL");
    ARG_CHECK(base, "pcanbnn_codec_derive: base is NULL");
    ARG_CHECK(X || binarizer != PCANBNN_BINARIZER_ITQ, "pcanbnn_codec_derive: X is NULL (ITQ trains on it)");
    ARG_CHECK(n >= 2 || binarizer != PCANBNN_BINARIZER_ITQ,
              "pcanbnn_codec_derive: need at least 2 training rows for ITQ, got %zu", n);
    ARG_CHECK(pca_dims >= 1 && pca_dims <= base->d,
              "pcanbnn_codec_derive: pca_dims = %zu, must be 1..%u (the base codec's PCA dims)", pca_dims, base->d);
    ARG_CHECK(bits >= 1 && bits <= 64, "pcanbnn_codec_derive: bits = %u, must be 1..64", bits);
    ARG_CHECK(pcanbnn_binarizer_name(binarizer), "pcanbnn_codec_derive: unknown binarizer %d", (int)binarizer);
    const size_t d = pca_dims, D = base->D, db = base->d;
    size_t rows = enc_binarizer_rows(binarizer, d, bits);
    ARG_CHECK(rows > 0, "pcanbnn_codec_derive: binarizer '%s' needs bits <= pca_dims (bits = %u, pca_dims = %zu)",
              pcanbnn_binarizer_name(binarizer), bits, pca_dims);
    pcanbnn_codec_t *c = codec_new(base->ctx, (uint32_t)D, (uint32_t)d, bits, (uint32_t)rows);
    double *R = malloc(rows * bits * sizeof *R);
    const int itq = binarizer == PCANBNN_BINARIZER_ITQ;
    float *Zf = itq ? malloc(n * d * sizeof *Zf) : NULL;
    double *Z = itq ? malloc(n * d * sizeof *Z) : NULL;
    pcanbnn_projector_t *proj = NULL;
    pcanbnn_status_t st = PCANBNN_OK;
    if (!c || !R || (itq && (!Zf || !Z))) {
        st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "pcanbnn_codec_derive: out of memory (n = %zu, d = %zu)", n, d);
        goto done;
    }
    /* the base's mean and its first d principal axes: what training on the same rows to d dims would give */
    memcpy(c->mean, base->mean, D * sizeof *c->mean);
    for (size_t i = 0; i < D; i++) memcpy(c->W + i * d, base->W + i * db, d * sizeof *c->W);
    memcpy(c->lambda, base->lambda, d * sizeof *c->lambda);
    if (itq) {
        /* the training rows' projections (without L2_AFTER, as in training), on the project kernel */
        st = pcanbnn_projector_create(&proj, base->ctx, c->mean, c->W, D, d, NULL, 0, 0,
                                      base->flags & PCANBNN_PROJECT_L2_BEFORE);
        if (!st) st = pcanbnn_projector_project(proj, Zf, X, n);
        if (st) {
            st = err_prefix(st, "pcanbnn_codec_derive");
            goto done;
        }
        for (size_t i = 0; i < n * d; i++) Z[i] = Zf[i];
    }
    st = train_rotation("pcanbnn_codec_derive", binarizer, Z, n, d, bits, seed, R, rows);
    if (st) goto done;
    codec_set_binarizer(c, R, binarizer, base->flags, seed, base->n_train, base->total_var);
done:
    pcanbnn_projector_destroy(proj);
    free(R);
    free(Zf);
    free(Z);
    return codec_finish(st, c, out);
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

PCANBNN_API pcanbnn_status_t pcanbnn_codec_load(pcanbnn_codec_t **out, pcanbnn_context_t *ctx, const char *path)
{
    ARG_CHECK(out, "pcanbnn_codec_load: out is NULL");
    ARG_CHECK(ctx, "pcanbnn_codec_load: ctx is NULL");
    ARG_CHECK(path, "pcanbnn_codec_load: path is NULL");
    if (!host_is_little_endian())
        return err_set(PCANBNN_ERR_UNSUPPORTED, "%s: big-endian hosts are not supported", path);
    char *buf = NULL;
    size_t size = 0;
    pcanbnn_status_t st = fio_read_file(path, &buf, &size);
    if (st) return st;
    const uint8_t *h = (const uint8_t *)buf;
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
    uint64_t want = CODEC_HEADER + (uint64_t)D * 4 + (uint64_t)D * d * 4 + (uint64_t)dp * bits * 4 + (uint64_t)d * 8;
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
#undef FAIL
    free(buf);
    *out = c;
    return PCANBNN_OK;
fail:
    pcanbnn_codec_destroy(c);
    free(buf);
    return st;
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

static pcanbnn_status_t ensure_projector(pcanbnn_codec_t *c)
{
    if (c->proj) return PCANBNN_OK;
    return pcanbnn_projector_create(&c->proj, c->ctx, c->mean, c->W, c->D, c->d, c->R, c->d_prime, c->bits, c->flags);
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_encode(pcanbnn_codec_t *codec, void *codes, const float *X, size_t n)
{
    ARG_CHECK(codec, "pcanbnn_codec_encode: codec is NULL");
    ARG_CHECK((codes && X) || n == 0, "pcanbnn_codec_encode: NULL codes or X");
    if (n == 0) return PCANBNN_OK;
    pcanbnn_status_t st = ensure_projector(codec);
    if (st) return err_prefix(st, "codec");
    return pcanbnn_projector_encode(codec->proj, codes, X, n);
}

PCANBNN_API pcanbnn_status_t pcanbnn_codec_project(pcanbnn_codec_t *codec, float *Z, const float *X, size_t n)
{
    ARG_CHECK(codec, "pcanbnn_codec_project: codec is NULL");
    ARG_CHECK((Z && X) || n == 0, "pcanbnn_codec_project: NULL Z or X");
    if (n == 0) return PCANBNN_OK;
    pcanbnn_status_t st = ensure_projector(codec);
    if (st) return err_prefix(st, "codec");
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
