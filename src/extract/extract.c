/* extract.c — the feature extraction pipeline (see extract.h). */
#define _POSIX_C_SOURCE 200809L
#include "extract/extract.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/error.h"
#include "core/fileio.h"
#include "cnn/cnn.h"
#include "core/context.h"
#include "cv/dnn.h"
#include "features/featset.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

pcanbnn_status_t extract_whole_image(void *user, const uint8_t *bgr, int width, int height, size_t stride,
                                     int32_t *boxes, size_t capacity, size_t *count)
{
    (void)user;
    (void)bgr;
    (void)stride;
    ARG_CHECK(capacity >= 1, "extract_whole_image: no room for a box");
    boxes[0] = 0;
    boxes[1] = 0;
    boxes[2] = width;
    boxes[3] = height;
    *count = 1;
    return PCANBNN_OK;
}

/* The public proposer as a box source. */
static pcanbnn_status_t parts_boxes(void *user, const uint8_t *bgr, int width, int height, size_t stride,
                                    int32_t *boxes, size_t capacity, size_t *count)
{
    return pcanbnn_parts_propose((const pcanbnn_parts_t *)user, boxes, NULL, capacity, count, bgr, width, height,
                                 stride);
}

/* One image of a batch. */
typedef struct work {
    const char *path;
    cv_image_t img;
    int32_t boxes[EXTRACT_MAX_PARTS * 4];
    size_t n;
    size_t first; /* index of its first crop in the batch */
    int failed;
    char err[512];
} work_t;

/* Growable output: per written image its name and part count, per part its box and descriptor. */
typedef struct acc {
    size_t dim;
    const char **names; /* borrowed from the caller's list */
    uint32_t *counts;
    size_t n_images, cap_images;
    int32_t *boxes;
    float *desc;
    size_t n_parts, cap_parts;
} acc_t;

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap) return 0;
    size_t c = *cap ? *cap : 64;
    while (c < need) c *= 2;
    void *q = realloc(*p, c * elem);
    if (!q) return -1;
    *p = q;
    *cap = c;
    return 0;
}

static pcanbnn_status_t acc_image(acc_t *a, const char *name, const int32_t *boxes, size_t n)
{
    size_t cap_i = a->cap_images, cap_p = a->cap_parts;
    if (grow((void **)&a->names, &cap_i, a->n_images + 1, sizeof *a->names)) goto oom;
    cap_i = a->cap_images;
    if (grow((void **)&a->counts, &cap_i, a->n_images + 1, sizeof *a->counts)) goto oom;
    a->cap_images = cap_i;
    if (grow((void **)&a->boxes, &cap_p, a->n_parts + n, 4 * sizeof *a->boxes)) goto oom;
    cap_p = a->cap_parts;
    if (grow((void **)&a->desc, &cap_p, a->n_parts + n, a->dim * sizeof *a->desc)) goto oom;
    a->cap_parts = cap_p;
    a->names[a->n_images] = name;
    a->counts[a->n_images] = (uint32_t)n;
    a->n_images++;
    memcpy(a->boxes + 4 * a->n_parts, boxes, n * 4 * sizeof *boxes);
    a->n_parts += n;
    return PCANBNN_OK;
oom:
    return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "feature extraction: out of memory at %zu parts", a->n_parts);
}

static void acc_free(acc_t *a)
{
    free(a->names);
    free(a->counts);
    free(a->boxes);
    free(a->desc);
}

/* Decode and propose (phase A), run in parallel over a batch; errors stay in the work item. */
static void decode_and_propose(work_t *w, extract_boxes_fn fn, void *user)
{
    pcanbnn_status_t st = cv_image_read(w->path, &w->img);
    if (st == PCANBNN_OK) {
        st = fn(user, w->img.data, w->img.width, w->img.height, w->img.stride, w->boxes, EXTRACT_MAX_PARTS, &w->n);
        if (st) err_prefix(st, "%s: parts", w->path);
        else if (w->n == 0) st = err_set(PCANBNN_ERR_FORMAT, "%s: no parts", w->path);
    }
    if (st) {
        w->failed = 1;
        snprintf(w->err, sizeof w->err, "%s (%s)", pcanbnn_last_error(), pcanbnn_status_string(st));
        cv_image_free(&w->img);
    }
}

pcanbnn_status_t extract_run(pcanbnn_model_t *model, extract_boxes_fn boxes_fn, void *boxes_user,
                             const char *proposer, const char *const *images, size_t n_images,
                             const char *out_path, pcanbnn_progress_fn progress, void *progress_user,
                             pcanbnn_extract_summary_t *summary)
{
    ARG_CHECK(model && boxes_fn && proposer && images && out_path, "extract_run: NULL argument");
    ARG_CHECK(n_images >= 1, "extract_run: no images");
    for (size_t i = 0; i < n_images; i++) ARG_CHECK(images[i] != NULL, "extract_run: image %zu is NULL", i);
    const double t0 = now_s();
    const cnn_manifest_t *man = &model->man;
    const size_t in_sz = (size_t)3 * man->input_width * man->input_height;
    const size_t row_sz = model->rows * model->K; /* dense-input floats per part */
    const int threads = ctx_threads(model->ctx);
    pcanbnn_extract_summary_t sum;
    memset(&sum, 0, sizeof sum);
    sum.images = n_images;

    acc_t acc;
    memset(&acc, 0, sizeof acc);
    acc.dim = model->dim;
    work_t *batch = calloc(EXTRACT_BATCH_IMAGES, sizeof *batch);
    float *input = NULL, *pending = NULL;
    size_t input_cap = 0, pending_cap = 0, n_pending = 0;
    pcanbnn_status_t st = batch ? PCANBNN_OK : err_set(PCANBNN_ERR_OUT_OF_MEMORY, "feature extraction");
    if (st == PCANBNN_OK && progress && progress(progress_user, "features", 0, n_images))
        st = err_set(PCANBNN_ERR_CANCELLED, "feature extraction cancelled");

    for (size_t b0 = 0; b0 < n_images && st == PCANBNN_OK; b0 += EXTRACT_BATCH_IMAGES) {
        const size_t nb = n_images - b0 < EXTRACT_BATCH_IMAGES ? n_images - b0 : EXTRACT_BATCH_IMAGES;
        double t = now_s();
        memset(batch, 0, nb * sizeof *batch);
        for (size_t i = 0; i < nb; i++) batch[i].path = images[b0 + i];
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (size_t i = 0; i < nb; i++) decode_and_propose(&batch[i], boxes_fn, boxes_user);

        size_t n_crops = 0;
        for (size_t i = 0; i < nb; i++) {
            batch[i].first = n_crops;
            if (!batch[i].failed) n_crops += batch[i].n;
        }
        if (n_crops && grow((void **)&input, &input_cap, n_crops, in_sz * sizeof(float))) {
            st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "feature extraction: %zu crops", n_crops);
            break;
        }
        /* phase C: crops, in parallel; each image fills its own slice of the batch input */
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (size_t i = 0; i < nb; i++) {
            work_t *w = &batch[i];
            if (w->failed) continue;
            uint8_t *scratch = malloc(in_sz);
            pcanbnn_status_t s = scratch ? cnn_crops(man, w->img.data, w->img.width, w->img.height, w->img.stride,
                                                     w->boxes, w->n, input + w->first * in_sz, scratch)
                                         : err_set(PCANBNN_ERR_OUT_OF_MEMORY, "crops");
            if (s) {
                w->failed = 1;
                snprintf(w->err, sizeof w->err, "%s: crops: %s (%s)", w->path, pcanbnn_last_error(),
                         pcanbnn_status_string(s));
            }
            free(scratch);
            cv_image_free(&w->img);
        }
        sum.seconds_parts += now_s() - t;

        /* the trunk over the batch's crops, appended to the pending dense rows (failed images' slices skipped) */
        t = now_s();
        if (n_crops && grow((void **)&pending, &pending_cap, n_pending + n_crops, row_sz * sizeof(float))) {
            st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "feature extraction: %zu parts", n_pending + n_crops);
            break;
        }
        for (size_t i = 0; i < nb && st == PCANBNN_OK; i++) {
            work_t *w = &batch[i];
            if (w->failed) continue;
            /* consecutive good images form one run: one trunk call per run of crops */
            size_t j = i, run = 0;
            while (j < nb && !batch[j].failed) run += batch[j++].n;
            st = cnn_trunk(model, input + w->first * in_sz, run, pending + n_pending * row_sz);
            if (st) break;
            for (size_t k = i; k < j && st == PCANBNN_OK; k++)
                st = acc_image(&acc, batch[k].path, batch[k].boxes, batch[k].n);
            n_pending += run;
            i = j - 1;
        }
        sum.seconds_trunk += now_s() - t;
        for (size_t i = 0; i < nb; i++)
            if (batch[i].failed) {
                sum.failed++;
                log_msg(PCANBNN_LOG_WARN, "skipped image %s", batch[i].err);
            }
        if (st) break;

        /* the dense stage once enough parts wait, or at the end */
        const int last = b0 + nb >= n_images;
        if (n_pending && (n_pending >= EXTRACT_DENSE_PARTS || last)) {
            t = now_s();
            st = cnn_dense(model, pending, n_pending, acc.desc + (acc.n_parts - n_pending) * acc.dim);
            n_pending = 0;
            sum.seconds_dense += now_s() - t;
            if (st) break;
        }
        if (progress && progress(progress_user, "features", b0 + nb, n_images))
            st = err_set(PCANBNN_ERR_CANCELLED, "feature extraction cancelled after %zu of %zu images", b0 + nb,
                         n_images);
    }
    if (batch)
        for (size_t i = 0; i < EXTRACT_BATCH_IMAGES; i++) cv_image_free(&batch[i].img);
    free(batch);
    free(input);
    free(pending);

    if (st == PCANBNN_OK && acc.n_images == 0)
        st = err_set(PCANBNN_ERR_FORMAT, "feature extraction: no image could be read (%zu of %zu failed)",
                     (size_t)sum.failed, n_images);
    if (st == PCANBNN_OK && (acc.n_parts > UINT32_MAX || acc.n_images > UINT32_MAX))
        st = err_set(PCANBNN_ERR_UNSUPPORTED, "feature extraction: %zu parts do not fit a feature file", acc.n_parts);
    if (st == PCANBNN_OK) {
        feat_set_t fs;
        st = featset_alloc(&fs, (uint32_t)acc.n_images, (uint32_t)acc.n_parts, (uint32_t)acc.dim);
        if (st == PCANBNN_OK) {
            uint32_t o = 0;
            for (size_t i = 0; i < acc.n_images; i++) {
                fs.off[i] = o;
                o += acc.counts[i];
                if (!(fs.names[i] = strdup(acc.names[i]))) st = PCANBNN_ERR_OUT_OF_MEMORY;
            }
            fs.off[acc.n_images] = o;
            memcpy(fs.boxes, acc.boxes, acc.n_parts * 4 * sizeof *fs.boxes);
            memcpy(fs.desc, acc.desc, acc.n_parts * acc.dim * sizeof *fs.desc);
            free(acc.desc); /* the largest array: do not hold it twice while the file is written */
            acc.desc = NULL;
            fs.model = strdup(man->name);
            fs.proposer = strdup(proposer);
            if (st || !fs.model || !fs.proposer)
                st = err_set(PCANBNN_ERR_OUT_OF_MEMORY, "feature extraction: names");
            else
                st = featfile_write(out_path, &fs);
            featset_free(&fs);
        }
    }
    sum.written = st == PCANBNN_OK ? acc.n_images : 0;
    sum.parts = st == PCANBNN_OK ? acc.n_parts : 0;
    acc_free(&acc);
    sum.seconds_total = now_s() - t0;
    if (summary) *summary = sum;
    return st;
}

PCANBNN_API pcanbnn_status_t pcanbnn_extract_features(pcanbnn_model_t *model, const pcanbnn_parts_t *parts,
                                                      const char *proposer_name, const char *const *images,
                                                      size_t n_images, const char *out_path,
                                                      pcanbnn_progress_fn progress, void *progress_user,
                                                      pcanbnn_extract_summary_t *summary)
{
    ARG_CHECK(model && images && out_path, "pcanbnn_extract_features: model, images or out_path is NULL");
    pcanbnn_status_t st = fio_check_output(out_path); /* before the long extraction, not after it */
    if (st) return st;
    if (!parts)
        return extract_run(model, extract_whole_image, NULL, proposer_name ? proposer_name : "whole-image", images,
                           n_images, out_path, progress, progress_user, summary);
    ARG_CHECK(proposer_name && proposer_name[0], "pcanbnn_extract_features: proposer_name is needed with parts");
    ARG_CHECK(pcanbnn_parts_max(parts) <= EXTRACT_MAX_PARTS,
              "pcanbnn_extract_features: the proposer gives up to %zu parts per image, at most %d are supported",
              pcanbnn_parts_max(parts), EXTRACT_MAX_PARTS);
    return extract_run(model, parts_boxes, (void *)parts, proposer_name, images, n_images, out_path, progress,
                       progress_user, summary);
}
