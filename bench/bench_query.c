/* bench_query.c — localization query latency and map memory as the map grows (bodw20, synthetic codes: 21
 * random 20-bit codes per image), side by side in one run:
 *   brute force on the OpenCL kernel ("opencl") and on its host twin ("host"), and the inverted multi-probe index
 *   ("inverted") at probe radii R = 1, 2, 3 (per-code minima exact up to R, capped above), plus what AUTO picks;
 *   each row reports hit_at_1, the share of queries whose source image is ranked first;
 *   map load time (memory-mapped file, every checksum verified, contents validated) per size, and the first
 *   brute-force query after it (which makes the kernel database).
 * Queries are noisy copies of map images (each bit flipped with probability 0.1), the situation of a robot
 * revisiting a place; latency is per single query (median and p99 over all queries of all runs).
 *
 * The bandwidth floor: per map size the stream bandwidth is measured in the same run (the best of 5 timings, each
 * ≥ 256 MB of parallel plain reads of a buffer of the codes' size, n · 21 · 20 bits), and every exact result (brute force on both
 * backends, the early-terminating search, AUTO at R = b) reports floor_ms = code bytes ÷ bandwidth and
 * latency_over_floor. The early-terminating search ("early", top 10, and "early-k1", top 1) reports the share of
 * queries it answered without the scan (early_share; the others fell back to it). Batches ("batch" rows, on the
 * OpenCL backend when there is one, else the host): 64 queries as 64 / B calls of
 * pcanbnn_session_query_codes_batch for B = 1, 8, 64, in queries per second, and the ratio to 64 single calls.
 * The load rows give load_ms and the first query after the load with first_over_median (first ÷ median brute
 * query latency of the same backend).
 * usage: bench_query [--quick] [--json] [--runs N] [--max-images N] */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common.h"
#include "pcanbnn.h"

#define BITS 20
#define PER 21
#define TOPK 10
#define NQ_BATCH 64

/* Stream bandwidth (bytes/s): the best of 5 parallel plain reads of `bytes` (at least 1 MB). */
static double stream_bandwidth(size_t bytes)
{
    if (bytes < (1u << 20)) bytes = 1u << 20;
    size_t nw = bytes / 8;
    unsigned long long *buf = malloc(nw * 8);
    if (!buf) return 0;
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < nw; i++) buf[i] = i * 0x9E3779B97F4A7C15ull;
    /* each timing reads the buffer `reps` times (≥ 256 MB in all), so that the parallel region's start and the
     * neighbours' time slices weigh little against the reads */
    const int reps = (int)(((size_t)256 << 20) / (nw * 8)) + 1;
    double best = 1e30;
    volatile unsigned long long sink = 0;
    for (int r = 0; r < 6; r++) {
        double t0 = bench_now();
        unsigned long long acc = 0;
#pragma omp parallel reduction(^ : acc)
        for (int k = 0; k < reps; k++) {
#pragma omp for schedule(static) nowait
            for (size_t i = 0; i < nw; i++) acc ^= buf[i];
        }
        double t = bench_now() - t0;
        sink ^= acc;
        if (r && t < best) best = t; /* r = 0: warm-up */
    }
    (void)sink;
    free(buf);
    return (double)nw * 8 * reps / best;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void die(const char *what, pcanbnn_status_t st)
{
    fprintf(stderr, "bench_query: %s: %s: %s\n", what, pcanbnn_status_string(st), pcanbnn_last_error());
    exit(1);
}

static void note(const bench_opts_t *o, const char *fmt, const char *a, unsigned long long b)
{
    if (o->json) return;
    fprintf(stderr, fmt, a, b);
    fflush(stderr);
}

static pcanbnn_map_t *build_map(pcanbnn_context_t *ctx, uint32_t n, unsigned long long seed)
{
    pcanbnn_map_t *m;
    pcanbnn_status_t st = pcanbnn_map_create(&m, ctx, PCANBNN_METHOD_BODW, BITS);
    if (st) die("map create", st);
    const uint32_t chunk = 100000;
    uint32_t *codes = malloc((size_t)chunk * PER * 4), *off = malloc((chunk + 1) * 4);
    for (uint32_t first = 0; first < n; first += chunk) {
        uint32_t c = n - first < chunk ? n - first : chunk;
        for (uint32_t i = 0; i <= c; i++) off[i] = i * PER;
        for (size_t i = 0; i < (size_t)c * PER; i++) codes[i] = (uint32_t)bench_rand64(&seed) & ((1u << BITS) - 1);
        st = pcanbnn_map_add_codes(m, codes, off, c, NULL, NULL);
        if (st) die("map add", st);
    }
    free(codes);
    free(off);
    return m;
}

/* Query i: image (i · 7919) mod n with every bit flipped with probability 0.1. */
static void make_query(const uint32_t *image_codes, uint32_t *q, unsigned long long *seed)
{
    for (int a = 0; a < PER; a++) {
        uint32_t c = image_codes[a];
        for (int b = 0; b < BITS; b++)
            if (bench_rand64(seed) % 10 == 0) c ^= 1u << b;
        q[a] = c;
    }
}

typedef struct {
    double median_ms, p99_ms;
    int path;
    double early_share; /* share of queries (first run) answered by the early search */
} lat_t;

static lat_t time_queries_k(pcanbnn_session_t *s, const uint32_t *queries, int nq, int runs,
                            pcanbnn_result_t (*out)[TOPK], size_t k)
{
    double *t = malloc((size_t)nq * runs * sizeof *t);
    pcanbnn_result_t res[TOPK];
    size_t got;
    int early = 0;
    for (int i = 0; i < nq && i < 3; i++) /* warm-up */
        if (pcanbnn_session_query_codes(s, res, k, &got, queries + (size_t)i * PER, PER)) die("query", -13);
    for (int r = 0; r < runs; r++)
        for (int i = 0; i < nq; i++) {
            double t0 = bench_now();
            pcanbnn_status_t st = pcanbnn_session_query_codes(s, res, k, &got, queries + (size_t)i * PER, PER);
            t[r * nq + i] = bench_now() - t0;
            if (st) die("query", st);
            if (out && r == 0) memcpy(out[i], res, got * sizeof *res);
            if (r == 0) {
                double p = 0;
                pcanbnn_session_get_option(s, PCANBNN_SESSION_OPT_LAST_PATH, &p);
                early += p == PCANBNN_SEARCH_EARLY;
            }
        }
    int n = nq * runs;
    qsort(t, (size_t)n, sizeof *t, cmp_double);
    lat_t l;
    l.median_ms = 1e3 * (n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]));
    int i99 = (int)(0.99 * (n - 1) + 0.5);
    l.p99_ms = 1e3 * t[i99];
    double path = 0;
    pcanbnn_session_get_option(s, PCANBNN_SESSION_OPT_LAST_PATH, &path);
    l.path = (int)path;
    l.early_share = (double)early / nq;
    free(t);
    return l;
}

static lat_t time_queries(pcanbnn_session_t *s, const uint32_t *queries, int nq, int runs,
                          pcanbnn_result_t (*out)[TOPK])
{
    return time_queries_k(s, queries, nq, runs, out, TOPK);
}

/* Median seconds of 64 queries as 64 / b batch calls (b = 0: 64 single calls). */
static double time_batch(pcanbnn_session_t *s, const uint32_t *queries, int b, int runs)
{
    static pcanbnn_result_t res[NQ_BATCH * TOPK];
    static size_t got[NQ_BATCH];
    uint32_t q_off[NQ_BATCH + 1];
    for (int i = 0; i <= NQ_BATCH; i++) q_off[i] = (uint32_t)(i * PER);
    double t[64];
    if (runs > 64) runs = 64;
    for (int r = 0; r <= runs; r++) { /* r = 0: warm-up */
        double t0 = bench_now();
        if (b == 0) {
            for (int i = 0; i < NQ_BATCH; i++)
                if (pcanbnn_session_query_codes(s, res, TOPK, got, queries + (size_t)i * PER, PER)) die("query", -13);
        } else {
            for (int i = 0; i < NQ_BATCH; i += b) {
                const pcanbnn_batch_t batch = {(size_t)b, q_off, TOPK, res, got, NULL, NULL};
                pcanbnn_status_t st = pcanbnn_session_query_codes_batch(s, &batch, queries + (size_t)i * PER);
                if (st) die("batch query", st);
            }
        }
        if (r) t[r - 1] = bench_now() - t0;
    }
    qsort(t, (size_t)runs, sizeof *t, cmp_double);
    return runs % 2 ? t[runs / 2] : 0.5 * (t[runs / 2 - 1] + t[runs / 2]);
}

static void report_floor(const char *backend, uint32_t n, int nq, int runs, int R, lat_t l, double bytes_per_image,
                         double hit1, double floor_ms, int early);
static void report(const char *backend, uint32_t n, int nq, int runs, int R, lat_t l, double bytes_per_image,
                   double hit1)
{
    report_floor(backend, n, nq, runs, R, l, bytes_per_image, hit1, 0, 0);
}
static void report_floor(const char *backend, uint32_t n, int nq, int runs, int R, lat_t l, double bytes_per_image,
                         double hit1, double floor_ms, int early)
{
    bench_result_begin("query", backend);
    bench_kv_int("images", n);
    bench_kv_int("queries", nq);
    bench_kv_int("bits", BITS);
    bench_kv_int("codes_per_image", PER);
    if (R >= 0) bench_kv_int("probe_radius", R);
    bench_kv_num("median_s", l.median_ms * 1e-3);
    bench_kv_int("runs", runs);
    bench_kv_num("latency_ms", l.median_ms);
    bench_kv_num("p99_ms", l.p99_ms);
    bench_kv_num("bytes_per_image", bytes_per_image);
    bench_kv_num("hit_at_1", hit1);
    if (floor_ms > 0) { /* an exact result: how far from reading every code once */
        bench_kv_num("floor_ms", floor_ms);
        bench_kv_num("latency_over_floor", l.median_ms / floor_ms);
    }
    if (early) bench_kv_num("early_share", l.early_share);
    bench_result_end();
}

/* Share of queries whose source image (the one the noisy query was made from) is ranked first. */
static double hit_at_1(pcanbnn_result_t (*got)[TOPK], int nq, uint32_t n)
{
    int hit = 0;
    for (int i = 0; i < nq; i++) hit += got[i][0].image == (uint32_t)((i * 7919ull) % n);
    return (double)hit / nq;
}

int main(int argc, char **argv)
{
    uint32_t max_images = 0;
    char *rest[64];
    int na = 0;
    for (int i = 0; i < argc && na < 63; i++) {
        if (!strcmp(argv[i], "--max-images") && i + 1 < argc) max_images = (uint32_t)strtoul(argv[++i], NULL, 10);
        else rest[na++] = argv[i];
    }
    rest[na] = NULL;
    bench_opts_t o;
    bench_parse(&o, na, rest, " [--max-images N]");
    if (!max_images) max_images = o.quick ? 100000 : 1000000;
    int nq = o.quick ? 10 : 30, runs = o.runs;
    bench_begin(&o);

    pcanbnn_context_t *host, *cl = NULL;
    pcanbnn_status_t st = pcanbnn_context_create(&host, PCANBNN_BACKEND_HOST, NULL);
    if (st) die("host context", st);
    if (pcanbnn_context_create(&cl, PCANBNN_BACKEND_OPENCL, NULL) != PCANBNN_OK) {
        note(&o, "bench_query: no OpenCL device (%s%llu): OpenCL rows skipped\n", pcanbnn_last_error(), 0);
        cl = NULL;
    }
    char path[256];
    snprintf(path, sizeof path, "/tmp/bench_query.%ld.map", (long)getpid());
    unsigned long long seed = 12345;
    for (uint32_t n = 1000; n <= max_images; n *= 10) {
        note(&o, "bench_query: %sbuilding a map of %llu images\n", "", n);
        pcanbnn_map_t *m = build_map(host, n, seed + n);
        pcanbnn_map_info_t info;
        pcanbnn_map_info(m, &info);
        double bpi = (double)info.bytes / n;
        /* queries: noisy copies of map images */
        const int nq_all = nq > NQ_BATCH ? nq : NQ_BATCH;
        uint32_t *queries = malloc((size_t)nq_all * PER * 4);
        /* the bandwidth floor of an exact query: every code read once */
        const double code_bytes = (double)n * PER * BITS / 8;
        const double bw = stream_bandwidth((size_t)code_bytes);
        const double floor_ms = bw > 0 ? 1e3 * code_bytes / bw : 0;
        bench_result_begin("bandwidth", "host");
        bench_kv_int("images", n);
        bench_kv_num("code_bytes", code_bytes);
        bench_kv_int("threads", omp_get_max_threads());
        bench_kv_num("median_s", bw > 0 ? code_bytes / bw : 0);
        bench_kv_num("gb_per_s", bw * 1e-9);
        bench_kv_num("floor_ms", floor_ms);
        bench_result_end();
        {
            pcanbnn_session_t *tmp;
            if ((st = pcanbnn_session_create(&tmp, m))) die("session", st);
            pcanbnn_session_destroy(tmp);
        }
        /* the map's codes are not exposed; regenerate image codes from the same stream as build_map */
        {
            unsigned long long s2 = seed + n;
            uint32_t *all = malloc((size_t)n * PER * 4);
            for (size_t i = 0; i < (size_t)n * PER; i++) all[i] = (uint32_t)bench_rand64(&s2) & ((1u << BITS) - 1);
            unsigned long long qs = 999;
            for (int i = 0; i < nq_all; i++)
                make_query(all + (size_t)((i * 7919ull) % n) * PER, queries + i * PER, &qs);
            free(all);
        }
        /* load time: save once, then load (mmap + checks + kernel database) with each backend */
        if ((st = pcanbnn_map_save(m, path))) die("save", st);
        pcanbnn_map_destroy(m);
        pcanbnn_context_t *ctxs[2] = {host, cl};
        const char *names[2] = {"host", "opencl"};
        pcanbnn_result_t(*exact)[TOPK] = malloc(nq * sizeof *exact);
        pcanbnn_result_t(*got)[TOPK] = malloc(nq * sizeof *got);
        for (int b = 0; b < 2; b++) {
            if (!ctxs[b]) continue;
            /* load = map + verify every checksum + validate; the kernel database is made on the first
             * brute-force query, timed separately (first_query_ms) */
            double lt[64], ft[64];
            int lr = runs > 64 ? 64 : runs;
            pcanbnn_map_t *l = NULL;
            for (int r = 0; r <= lr; r++) { /* r = 0: warm-up (page cache) */
                if (l) pcanbnn_map_destroy(l);
                double t0 = bench_now();
                if ((st = pcanbnn_map_load(&l, ctxs[b], path))) die("load", st);
                double t1 = bench_now();
                pcanbnn_session_t *fs;
                pcanbnn_result_t fr[TOPK];
                size_t fg;
                if ((st = pcanbnn_session_create(&fs, l))) die("session", st);
                pcanbnn_session_set_option(fs, PCANBNN_SESSION_OPT_SEARCH, PCANBNN_SEARCH_BRUTE);
                if ((st = pcanbnn_session_query_codes(fs, fr, TOPK, &fg, queries, PER))) die("query", st);
                double t2 = bench_now();
                pcanbnn_session_destroy(fs);
                if (r) {
                    lt[r - 1] = t1 - t0;
                    ft[r - 1] = t2 - t1;
                }
            }
            qsort(lt, (size_t)lr, sizeof *lt, cmp_double);
            qsort(ft, (size_t)lr, sizeof *ft, cmp_double);
            double lmed = lr % 2 ? lt[lr / 2] : 0.5 * (lt[lr / 2 - 1] + lt[lr / 2]);
            double fmed = lr % 2 ? ft[lr / 2] : 0.5 * (ft[lr / 2 - 1] + ft[lr / 2]);

            pcanbnn_session_t *s;
            if ((st = pcanbnn_session_create(&s, l))) die("session", st);
            pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_SEARCH, PCANBNN_SEARCH_BRUTE);
            note(&o, "bench_query: brute force, %s\n", names[b], 0);
            lat_t lb = time_queries(s, queries, nq, runs, b == 0 ? exact : got);
            report_floor(names[b], n, nq, runs, -1, lb, bpi, hit_at_1(b == 0 ? exact : got, nq, n), floor_ms, 0);
            if (b == 1) /* the OpenCL answers are the host's */
                for (int i = 0; i < nq; i++)
                    if (memcmp(exact[i], got[i], sizeof exact[i]) != 0) {
                        fprintf(stderr, "bench_query: OpenCL and host top-%d differ for query %d\n", TOPK, i);
                        exit(1);
                    }
            bench_result_begin("load", names[b]);
            bench_kv_int("images", n);
            bench_kv_int("file_bytes", (long long)info.bytes);
            bench_kv_num("median_s", lmed);
            bench_kv_int("runs", lr);
            bench_kv_num("load_ms", lmed * 1e3);
            bench_kv_num("first_query_ms", fmed * 1e3);
            bench_kv_num("first_over_median", fmed * 1e3 / lb.median_ms);
            bench_result_end();
            /* the early-terminating exact search (same answers as the scan: checked) and AUTO at R = b */
            if (b == 0) {
                static const pcanbnn_search_t ex[2] = {PCANBNN_SEARCH_EARLY, PCANBNN_SEARCH_AUTO};
                for (int e = 0; e < 2; e++) {
                    pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_SEARCH, ex[e]);
                    note(&o, "bench_query: %s exact search\n", e ? "auto" : "early-terminating", 0);
                    lat_t le = time_queries(s, queries, nq, runs, got);
                    for (int i = 0; i < nq; i++)
                        if (memcmp(exact[i], got[i], sizeof exact[i]) != 0) {
                            fprintf(stderr, "bench_query: %s top-%d differs from brute force for query %d\n",
                                    e ? "auto" : "early", TOPK, i);
                            exit(1);
                        }
                    report_floor(e ? (le.path == PCANBNN_SEARCH_EARLY ? "auto-early" : "auto-exact") : "early", n, nq,
                                 runs, BITS, le, bpi, hit_at_1(got, nq, n), floor_ms, 1);
                }
                /* the same at k = 1 (the bounds separate the revisited image from the rest far more often) */
                pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_SEARCH, PCANBNN_SEARCH_EARLY);
                lat_t l1 = time_queries_k(s, queries, nq, runs, got, 1);
                pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_SEARCH, PCANBNN_SEARCH_BRUTE);
                for (int i = 0; i < nq; i++)
                    if (got[i][0].image != exact[i][0].image || got[i][0].score != exact[i][0].score) {
                        fprintf(stderr, "bench_query: early top-1 differs from brute force for query %d\n", i);
                        exit(1);
                    }
                report_floor("early-k1", n, nq, runs, BITS, l1, bpi, hit_at_1(got, nq, n), floor_ms, 1);
            }
            /* batches on the OpenCL backend (the host's when there is none) */
            if (b == 1 || (b == 0 && !cl)) {
                pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_SEARCH, PCANBNN_SEARCH_BRUTE);
                note(&o, "bench_query: batches, %s\n", names[b], 0);
                double single = time_batch(s, queries, 0, runs);
                static const int sizes[3] = {1, 8, 64};
                for (int z = 0; z < 3; z++) {
                    double tb = time_batch(s, queries, sizes[z], runs);
                    bench_result_begin("batch", names[b]);
                    bench_kv_int("images", n);
                    bench_kv_int("batch", sizes[z]);
                    bench_kv_int("queries", NQ_BATCH);
                    bench_kv_int("runs", runs);
                    bench_kv_num("median_s", tb);
                    bench_kv_num("queries_per_s", NQ_BATCH / tb);
                    bench_kv_num("single_queries_per_s", NQ_BATCH / single);
                    bench_kv_num("over_single", single / tb);
                    bench_result_end();
                }
            }
            if (b == 0) {
                for (int R = 1; R <= 3; R++) {
                    note(&o, "bench_query: inverted, R = %s%llu\n", "", (unsigned long long)R);
                    pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_SEARCH, PCANBNN_SEARCH_INVERTED);
                    pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_PROBE_RADIUS, R);
                    lat_t li = time_queries(s, queries, nq, runs, got);
                    report("inverted", n, nq, runs, R, li, bpi, hit_at_1(got, nq, n));
                    /* what AUTO picks at this radius (same answers as both paths, by construction) */
                    pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_SEARCH, PCANBNN_SEARCH_AUTO);
                    lat_t la = time_queries(s, queries, nq, runs, got);
                    report(la.path == PCANBNN_SEARCH_INVERTED ? "auto-inverted" : "auto-brute", n, nq, runs, R, la,
                           bpi, hit_at_1(got, nq, n));
                }
                pcanbnn_session_set_option(s, PCANBNN_SESSION_OPT_PROBE_RADIUS, BITS);
            }
            pcanbnn_session_destroy(s);
            pcanbnn_map_destroy(l);
        }
        free(exact);
        free(got);
        free(queries);
        unlink(path);
    }
    bench_end();
    pcanbnn_context_destroy(cl);
    pcanbnn_context_destroy(host);
    return 0;
}
