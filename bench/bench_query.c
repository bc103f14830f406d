/* bench_query.c — localization query latency and map memory as the map grows (bodw20, synthetic codes: 21
 * random 20-bit codes per image), side by side in one run:
 *   brute force on the OpenCL kernel ("opencl") and on its host twin ("host"), and the inverted multi-probe index
 *   ("inverted") at probe radii R = 1, 2, 3 (per-code minima exact up to R, capped above), plus what AUTO picks;
 *   each row reports hit_at_1, the share of queries whose source image is ranked first;
 *   map load time (memory-mapped file, every checksum verified, contents validated) per size, and the first
 *   brute-force query after it (which makes the kernel database).
 * Queries are noisy copies of map images (each bit flipped with probability 0.1), the situation of a robot
 * revisiting a place; latency is per single query (median and p99 over all queries of all runs).
 * usage: bench_query [--quick] [--json] [--runs N] [--max-images N] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common.h"
#include "pcanbnn.h"

#define BITS 20
#define PER 21
#define TOPK 10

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
} lat_t;

static lat_t time_queries(pcanbnn_session_t *s, const uint32_t *queries, int nq, int runs,
                          pcanbnn_result_t (*out)[TOPK])
{
    double *t = malloc((size_t)nq * runs * sizeof *t);
    pcanbnn_result_t res[TOPK];
    size_t got;
    for (int i = 0; i < nq && i < 3; i++) /* warm-up */
        if (pcanbnn_session_query_codes(s, res, TOPK, &got, queries + (size_t)i * PER, PER)) die("query", -13);
    for (int r = 0; r < runs; r++)
        for (int i = 0; i < nq; i++) {
            double t0 = bench_now();
            pcanbnn_status_t st = pcanbnn_session_query_codes(s, res, TOPK, &got, queries + (size_t)i * PER, PER);
            t[r * nq + i] = bench_now() - t0;
            if (st) die("query", st);
            if (out && r == 0) memcpy(out[i], res, sizeof res);
        }
    int n = nq * runs;
    qsort(t, (size_t)n, sizeof *t, cmp_double);
    lat_t l;
    l.median_ms = 1e3 * (n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]));
    int k = (int)(0.99 * (n - 1) + 0.5);
    l.p99_ms = 1e3 * t[k];
    int64_t path;
    pcanbnn_session_get_option(s, PCANBNN_SESSION_LAST_PATH, &path);
    l.path = (int)path;
    free(t);
    return l;
}

static void report(const char *backend, uint32_t n, int nq, int runs, int R, lat_t l, double bytes_per_image,
                   double hit1)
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
        uint32_t *queries = malloc((size_t)nq * PER * 4);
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
            for (int i = 0; i < nq; i++) make_query(all + (size_t)((i * 7919ull) % n) * PER, queries + i * PER, &qs);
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
                pcanbnn_session_set_option(fs, PCANBNN_SESSION_SEARCH, PCANBNN_SEARCH_BRUTE);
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
            bench_result_begin("load", names[b]);
            bench_kv_int("images", n);
            bench_kv_int("file_bytes", (long long)info.bytes);
            bench_kv_num("median_s", lmed);
            bench_kv_int("runs", lr);
            bench_kv_num("load_ms", lmed * 1e3);
            bench_kv_num("first_query_ms", fmed * 1e3);
            bench_result_end();

            pcanbnn_session_t *s;
            if ((st = pcanbnn_session_create(&s, l))) die("session", st);
            pcanbnn_session_set_option(s, PCANBNN_SESSION_SEARCH, PCANBNN_SEARCH_BRUTE);
            note(&o, "bench_query: brute force, %s\n", names[b], 0);
            lat_t lb = time_queries(s, queries, nq, runs, b == 0 ? exact : got);
            report(names[b], n, nq, runs, -1, lb, bpi, hit_at_1(b == 0 ? exact : got, nq, n));
            if (b == 0) {
                for (int R = 1; R <= 3; R++) {
                    note(&o, "bench_query: inverted, R = %s%llu\n", "", (unsigned long long)R);
                    pcanbnn_session_set_option(s, PCANBNN_SESSION_SEARCH, PCANBNN_SEARCH_INVERTED);
                    pcanbnn_session_set_option(s, PCANBNN_SESSION_PROBE_RADIUS, R);
                    lat_t li = time_queries(s, queries, nq, runs, got);
                    report("inverted", n, nq, runs, R, li, bpi, hit_at_1(got, nq, n));
                    /* what AUTO picks at this radius (same answers as both paths, by construction) */
                    pcanbnn_session_set_option(s, PCANBNN_SESSION_SEARCH, PCANBNN_SEARCH_AUTO);
                    lat_t la = time_queries(s, queries, nq, runs, got);
                    report(la.path == PCANBNN_SEARCH_INVERTED ? "auto-inverted" : "auto-brute", n, nq, runs, R, la,
                           bpi, hit_at_1(got, nq, n));
                }
                pcanbnn_session_set_option(s, PCANBNN_SESSION_PROBE_RADIUS, BITS);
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
