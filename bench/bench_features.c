/* bench_features.c — the feature pipeline per stage on the default model (models/efficientnet-lite0, from
 * `make model`), 640 × 480 images with 21 parts each, in one run:
 *   parts   EdgeBoxes proposals (pcanbnn_parts_propose, default options)           backend "opencv"
 *   crops   crop + warp + preprocess of the 21 boxes                                 backend "opencv"
 *   trunk   OpenCV dnn forward of the 21 crops up to trunk_out (320 × 7 × 7)         backend "opencv"
 *   dense   the head (1×1 conv 320 → 1280 + ReLU6 + mean over 49) on our kernel, batched over the parts of
 *           `images` images at once                                                  backend "host" / "opencl"
 *   full    OpenCV dnn forward of the same 21 crops through the whole head ("pool"): the complete model in
 *           OpenCV, the reference that trunk + dense is measured against            backend "opencv-full"
 * Each result: {"bench": "features", "stage", "backend", "images", "parts", "median_s", "runs", "images_per_s",
 * "parts_per_s"}; images_per_s counts images of 21 parts. trunk and full take turns run by run. usage: bench_features [--quick] [--json] [--runs N] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cnn/cnn.h"
#include "common.h"
#include "cv/dnn.h"
#include "pcanbnn.h"

#define W 640
#define H 480
#define NB 21

typedef struct arg {
    pcanbnn_model_t *model;
    pcanbnn_model_t *full; /* a second instance: asking one OpenCV Net for other outputs re-plans it each time */
    const pcanbnn_parts_t *parts;
    const uint8_t *img;
    int32_t *boxes;
    float *input, *rows, *desc;
    uint8_t *scratch;
    size_t n; /* parts per call */
    pcanbnn_codec_t *codec;
    uint32_t *codes;
    int failed;
} arg_t;

static void run_parts(void *p)
{
    arg_t *a = p;
    size_t count = 0;
    if (pcanbnn_parts_propose(a->parts, a->boxes, NULL, NB, &count, a->img, W, H, (size_t)W * 3)) a->failed = 1;
}
static void run_crops(void *p)
{
    arg_t *a = p;
    if (cnn_crops(&a->model->man, a->img, W, H, (size_t)W * 3, a->boxes, NB, a->input, a->scratch)) a->failed = 1;
}
static void run_codes(void *p)
{
    arg_t *a = p;
    if (pcanbnn_codec_encode(a->codec, a->codes, a->desc, a->n)) a->failed = 1;
}
static void run_trunk(void *p)
{
    arg_t *a = p;
    if (cnn_trunk(a->model, a->input, NB, a->rows)) a->failed = 1;
}
static void run_dense(void *p)
{
    arg_t *a = p;
    if (cnn_dense(a->model, a->rows, a->n, a->desc)) a->failed = 1;
}
static void run_full(void *p)
{
    arg_t *a = p;
    const char *layer = "pool";
    const cnn_manifest_t *m = &a->model->man;
    for (size_t i0 = 0; i0 < NB; i0 += CNN_TRUNK_CHUNK) {
        size_t nb = NB - i0 < CNN_TRUNK_CHUNK ? NB - i0 : CNN_TRUNK_CHUNK;
        cvdnn_blob_t out;
        if (cvdnn_forward(a->full->net, a->input + i0 * 3 * m->input_width * m->input_height, (int)nb, 3,
                          m->input_height, m->input_width, &layer, 1, &out)) {
            a->failed = 1;
            return;
        }
        cvdnn_blob_free(&out);
    }
}

static int cmp_double(const void *x, const void *y)
{
    const double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

/* Time f and g taking turns, run by run after one warm-up each, so that drifting load on a shared machine hits
 * both alike; medians into *tf, *tg. */
static void median_pair(void (*f)(void *), void (*g)(void *), void *arg, int runs, double *tf, double *tg)
{
    double a[64], b[64];
    if (runs > 64) runs = 64;
    f(arg);
    g(arg);
    for (int r = 0; r < runs; r++) {
        double t0 = bench_now();
        f(arg);
        double t1 = bench_now();
        g(arg);
        a[r] = t1 - t0;
        b[r] = bench_now() - t1;
    }
    qsort(a, (size_t)runs, sizeof *a, cmp_double);
    qsort(b, (size_t)runs, sizeof *b, cmp_double);
    *tf = runs % 2 ? a[runs / 2] : 0.5 * (a[runs / 2 - 1] + a[runs / 2]);
    *tg = runs % 2 ? b[runs / 2] : 0.5 * (b[runs / 2 - 1] + b[runs / 2]);
}

static void report(const char *stage, const char *backend, size_t images, double t, int runs)
{
    bench_result_begin("features", backend);
    bench_kv_str("stage", stage);
    bench_kv_int("images", (long long)images);
    bench_kv_int("parts", (long long)(images * NB));
    bench_kv_int("width", W);
    bench_kv_int("height", H);
    bench_kv_num("median_s", t);
    bench_kv_int("runs", runs);
    bench_kv_num("images_per_s", (double)images / t);
    bench_kv_num("parts_per_s", (double)(images * NB) / t);
    bench_result_end();
}

/* A 640 × 480 street-like test image: sky, façade blocks with windows, a road (seeded, deterministic). */
static uint8_t *make_image(void)
{
    uint8_t *img = malloc((size_t)W * H * 3);
    unsigned long long s = 12345;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint8_t *p = img + 3 * ((size_t)y * W + x);
            int block = x / 90, top = 80 + (block * 37) % 90;
            int r, g, b;
            if (y < top) r = 150, g = 190, b = 235;
            else if (y > 380) r = g = b = 90;
            else {
                r = 120 + (block * 53) % 100, g = 90 + (block * 31) % 80, b = 70 + (block * 17) % 60;
                if ((x % 90) > 15 && (x % 90) < 40 && (y % 50) > 15 && (y % 50) < 38) r = g = b = 40;
            }
            int nse = (int)(bench_rand64(&s) % 17) - 8;
            p[0] = (uint8_t)(b + nse < 0 ? 0 : b + nse > 255 ? 255 : b + nse);
            p[1] = (uint8_t)(g + nse < 0 ? 0 : g + nse > 255 ? 255 : g + nse);
            p[2] = (uint8_t)(r + nse < 0 ? 0 : r + nse > 255 ? 255 : r + nse);
        }
    return img;
}

int main(int argc, char **argv)
{
    bench_opts_t o;
    bench_parse(&o, argc, argv, "");
    const char *manifest = "models/efficientnet-lite0/manifest";
    if (access(manifest, R_OK) != 0) {
        fprintf(stderr, "bench_features: %s is missing: run `make model` first\n", manifest);
        return 1;
    }
    bench_begin(&o);
    pcanbnn_context_t *host = NULL, *ocl = NULL;
    if (pcanbnn_context_create(&host, PCANBNN_BACKEND_HOST, NULL)) {
        fprintf(stderr, "bench_features: context: %s\n", pcanbnn_last_error());
        return 1;
    }
    if (pcanbnn_context_create(&ocl, PCANBNN_BACKEND_OPENCL, NULL)) ocl = NULL;
    pcanbnn_model_t *model = NULL;
    if (pcanbnn_model_open(&model, host, manifest)) {
        fprintf(stderr, "bench_features: model: %s\n", pcanbnn_last_error());
        return 1;
    }
    const size_t dense_images = o.quick ? 4 : 16;
    const cnn_manifest_t *m = &model->man;
    const size_t in_sz = (size_t)3 * m->input_width * m->input_height, row_sz = model->rows * model->K;
    arg_t a;
    memset(&a, 0, sizeof a);
    a.model = model;
    a.img = make_image();
    a.boxes = malloc(NB * 4 * sizeof(int32_t));
    a.input = malloc(NB * in_sz * sizeof(float));
    a.scratch = malloc(in_sz);
    a.rows = malloc(dense_images * NB * row_sz * sizeof(float));
    a.desc = malloc(dense_images * NB * model->dim * sizeof(float));

    /* parts: EdgeBoxes on the image; if fewer than 21 come back, the rest are fixed boxes so later stages
     * always see 21 parts */
    pcanbnn_parts_t *parts = NULL;
    size_t count = 0;
    if (pcanbnn_parts_create(&parts, PCANBNN_PROPOSER_EDGEBOXES, NULL) == PCANBNN_OK) {
        a.parts = parts;
        double t = bench_median(run_parts, &a, o.runs);
        if (!a.failed) report("parts", "opencv", 1, t, o.runs);
        if (pcanbnn_parts_propose(parts, a.boxes, NULL, NB, &count, a.img, W, H, (size_t)W * 3)) count = 0;
    } else {
        fprintf(stderr, "bench_features: no proposer (%s): parts stage skipped\n", pcanbnn_last_error());
    }
    for (size_t i = count; i < NB; i++) {
        int32_t *b = a.boxes + 4 * i;
        b[0] = (int32_t)(i * 23 % 400), b[1] = (int32_t)(i * 17 % 300), b[2] = 120 + (int32_t)(i * 7 % 100),
        b[3] = 100 + (int32_t)(i * 11 % 80);
    }
    a.failed = 0;
    double t = bench_median(run_crops, &a, o.runs);
    report("crops", "opencv", 1, t, o.runs);
    /* the trunk and the complete model in OpenCV take turns (the comparison the pipeline is measured by), each on
     * its own network instance */
    double t_full;
    if (pcanbnn_model_open(&a.full, host, manifest)) {
        fprintf(stderr, "bench_features: model: %s\n", pcanbnn_last_error());
        return 1;
    }
    median_pair(run_trunk, run_full, &a, o.runs, &t, &t_full);
    report("trunk", "opencv", 1, t, o.runs);
    report("full", "opencv-full", 1, t_full, o.runs);
    /* OpenCV's own cost of the dense stage on the same crops: the complete model runs trunk + head + pool, so
     * full − trunk, both medians of the same alternating runs (a difference of two noisy medians: read it with
     * the "dense" results below, per image) */
    if (t_full > t) report("dense", "opencv-full-minus-trunk", 1, t_full - t, o.runs);
    /* dense over the parts of many images: the one image's rows repeated */
    for (size_t i = 1; i < dense_images; i++)
        memcpy(a.rows + i * NB * row_sz, a.rows, NB * row_sz * sizeof(float));
    a.n = dense_images * NB;
    t = bench_median(run_dense, &a, o.runs);
    report("dense", "host", dense_images, t, o.runs);
    if (ocl) {
        pcanbnn_model_t *mo = NULL;
        if (pcanbnn_model_open(&mo, ocl, manifest) == PCANBNN_OK) {
            arg_t b = a;
            b.model = mo;
            t = bench_median(run_dense, &b, o.runs);
            if (!b.failed) report("dense", "opencl", dense_images, t, o.runs);
            pcanbnn_model_destroy(mo);
        }
    }
    /* PCA + codes: a codec (PCA 128, ITQ 20 bits) trained on these descriptors, encoding them on each backend */
    pcanbnn_context_t *ctxs[2] = {host, ocl};
    static const char *names[2] = {"host", "opencl"};
    for (int c = 0; c < 2 && !a.failed; c++) {
        if (!ctxs[c]) continue;
        pcanbnn_codec_t *codec = NULL;
        const size_t rows = dense_images * NB;
        size_t pd = model->dim < 128 ? model->dim : 128;
        if (pcanbnn_codec_train(&codec, ctxs[c], a.desc, rows, model->dim, pd, 20, PCANBNN_BINARIZER_ITQ, 1,
                                PCANBNN_PROJECT_L2_BEFORE | PCANBNN_PROJECT_L2_AFTER)) {
            fprintf(stderr, "bench_features: codec: %s\n", pcanbnn_last_error());
            break;
        }
        a.codec = codec;
        a.codes = malloc(rows * sizeof(uint32_t));
        t = bench_median(run_codes, &a, o.runs);
        if (!a.failed) report("codes", names[c], dense_images, t, o.runs);
        free(a.codes);
        pcanbnn_codec_destroy(codec);
    }
    if (a.failed) fprintf(stderr, "bench_features: a stage failed: %s\n", pcanbnn_last_error());
    bench_end();
    pcanbnn_parts_destroy(parts);
    free((void *)a.img);
    free(a.boxes);
    free(a.input);
    free(a.scratch);
    free(a.rows);
    free(a.desc);
    pcanbnn_model_destroy(a.full);
    pcanbnn_model_destroy(model);
    pcanbnn_context_destroy(ocl);
    pcanbnn_context_destroy(host);
    return a.failed ? 1 : 0;
}
