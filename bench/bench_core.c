/* bench_core.c — footprint of the core on a board: binary sizes, map load time, peak memory and query latency
 * while serving a large bodw20 map.
 *
 *   bench_core [--quick] [--json] [--runs N]
 *
 * Results (docs/benchmarks.md "Benchmark output"):
 *   footprint/static  the localize example linked statically with the core ($(BUILD)/examples/localize-static),
 *                     stripped (a copy, by `strip` or $STRIP): what a board carries
 *   footprint/shared  libpcanbnn_core.so (the symlink followed), as built and stripped
 *   load/host         pcanbnn_map_load + destroy of a saved map of 10^5 images (10^4 with --quick), 21 random
 *                     20-bit codes each, with the default inverted file; warm page cache (the file was just
 *                     written), median of --runs
 *   query/<path>      latency of pcanbnn_session_query_codes, 21 codes, k = 10, host backend, in a fresh process
 *                     (median and p99 over 200 queries, 100 with --quick); <path> is the search the session chose
 *   memory/host       peak RSS (VmHWM) of that process, before loading (program and libraries) and after serving
 *                     the queries; the map's bytes per image in memory and on disk
 * The serving process is this program again (fork + exec of /proc/self/exe with --serve), so its peak RSS holds
 * neither the map builder's memory nor anything else this process allocated; it reports back through a pipe.
 * The sizes are looked up next to this program (bench_core lives in the build folder); a missing file is
 * reported and its result left out. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <limits.h>
#include <spawn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "common.h"
#include "pcanbnn.h"

extern char **environ;

enum { CODES = 21, BITS = 20, K = 10, BATCH = 8192 };
#define SEED 0xC0DEC0DEull

static void die(const char *what, pcanbnn_status_t st)
{
    fprintf(stderr, "bench_core: %s: %s: %s\n", what, pcanbnn_status_string(st), pcanbnn_last_error());
    exit(1);
}

/* Code p of map image i: a stateless hash, so the serving process can make queries near map images without
 * holding the map's codes itself. */
static uint32_t map_code(size_t i, unsigned p)
{
    unsigned long long s = SEED ^ ((unsigned long long)i * CODES + p) * 0x9E3779B97F4A7C15ull;
    return (uint32_t)bench_rand64(&s) & ((1u << BITS) - 1);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* VmHWM (peak resident set) of this process in bytes, or 0 if /proc is not there. */
static long long peak_rss(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long long kb = 0;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "VmHWM: %lld kB", &kb) == 1) break;
    if (f) fclose(f);
    return kb * 1024;
}

static long long file_size(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0 ? (long long)sb.st_size : -1;
}

/* ---- the serving process: load, query, report "base_rss peak_rss median_s p99_s path" on fd ---- */

static int serve(const char *map_path, int fd, int n_queries)
{
    long long base = peak_rss();
    pcanbnn_context_t *ctx;
    pcanbnn_map_t *map;
    pcanbnn_session_t *ses;
    pcanbnn_status_t st;
    if ((st = pcanbnn_context_create(&ctx, PCANBNN_BACKEND_HOST, NULL))) die("serve: context", st);
    if ((st = pcanbnn_map_load(&map, ctx, map_path))) die("serve: map load", st);
    if ((st = pcanbnn_session_create(&ses, map))) die("serve: session", st);
    size_t n_images = pcanbnn_map_images(map);
    double *lat = malloc((size_t)n_queries * sizeof *lat);
    if (!lat) die("serve", PCANBNN_ERR_OUT_OF_MEMORY);
    unsigned long long rng = SEED + 1;
    /* a query seen near map image j: 16 of its codes with 0-2 flipped bits, 5 codes of things not in the map */
    for (int q = -1; q < n_queries; q++) { /* q = -1: warm-up (builds the search structures on first use) */
        uint32_t codes[CODES];
        size_t j = (size_t)(bench_rand64(&rng) % n_images);
        for (unsigned p = 0; p < CODES; p++) {
            uint32_t c = p < 16 ? map_code(j, p) : (uint32_t)bench_rand64(&rng);
            for (unsigned f = (unsigned)(bench_rand64(&rng) % 3); p < 16 && f > 0; f--)
                c ^= 1u << (bench_rand64(&rng) % BITS);
            codes[p] = c & ((1u << BITS) - 1);
        }
        pcanbnn_result_t res[K];
        size_t got;
        double t0 = bench_now();
        if ((st = pcanbnn_session_query_codes(ses, res, K, &got, codes, CODES))) die("serve: query", st);
        if (q >= 0) lat[q] = bench_now() - t0;
    }
    qsort(lat, (size_t)n_queries, sizeof *lat, cmp_double);
    double med = n_queries % 2 ? lat[n_queries / 2] : 0.5 * (lat[n_queries / 2 - 1] + lat[n_queries / 2]);
    double p99 = lat[(size_t)(0.99 * (n_queries - 1) + 0.5)];
    double path_v = 0;
    pcanbnn_session_get_option(ses, PCANBNN_SESSION_OPT_LAST_PATH, &path_v);
    int64_t path = (int64_t)path_v;
    static const char *paths[] = {"auto", "brute", "inverted", "kdtree"};
    char msg[256];
    int len = snprintf(msg, sizeof msg, "%lld %lld %.9g %.9g %s\n", base, peak_rss(), med, p99,
                       path >= 0 && path < 4 ? paths[path] : "unknown");
    if (write(fd, msg, (size_t)len) != len) return 1;
    free(lat);
    pcanbnn_session_destroy(ses);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    return 0;
}

/* ---- sizes ---- */

/* Size of a stripped copy of path (strip, or $STRIP for a cross toolchain), or -1. */
static long long stripped_size(const char *path, const char *tmpdir)
{
    char out[PATH_MAX];
    snprintf(out, sizeof out, "%s/stripped", tmpdir);
    const char *strip = getenv("STRIP") ? getenv("STRIP") : "strip";
    char *argv[] = {(char *)strip, "-o", out, (char *)path, NULL};
    pid_t pid;
    int status;
    if (posix_spawnp(&pid, strip, NULL, NULL, argv, environ) != 0) return -1;
    if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return -1;
    long long n = file_size(out);
    unlink(out);
    return n;
}

static void sizes(const char *build, const char *tmpdir)
{
    char path[PATH_MAX + 64], real[PATH_MAX]; /* build is at most PATH_MAX: room for the file names */
    snprintf(path, sizeof path, "%s/examples/localize-static", build);
    long long raw = file_size(path), stripped = raw >= 0 ? stripped_size(path, tmpdir) : -1;
    if (stripped < 0) {
        fprintf(stderr, "bench_core: %s missing or not strippable (make examples): static size left out\n", path);
    } else {
        bench_result_begin("footprint", "static");
        bench_kv_str("file", "examples/localize-static");
        bench_kv_int("bytes", stripped);
        bench_kv_int("unstripped_bytes", raw);
        bench_result_end();
    }
    snprintf(path, sizeof path, "%s/libpcanbnn_core.so", build);
    if (!realpath(path, real)) {
        fprintf(stderr, "bench_core: %s missing (make core): shared size left out\n", path);
        return;
    }
    bench_result_begin("footprint", "shared");
    bench_kv_str("file", basename(real));
    bench_kv_int("bytes", file_size(real));
    bench_kv_int("stripped_bytes", stripped_size(real, tmpdir));
    bench_result_end();
}

/* ---- the map ---- */

static void build_map(pcanbnn_context_t *ctx, size_t n_images, const char *path)
{
    pcanbnn_map_t *map;
    pcanbnn_status_t st;
    if ((st = pcanbnn_map_create(&map, ctx, PCANBNN_METHOD_BODW, BITS))) die("map create", st);
    uint32_t *codes = malloc((size_t)BATCH * CODES * sizeof *codes), off[BATCH + 1];
    char *names = malloc((size_t)BATCH * 32);
    const char *name_ptr[BATCH];
    pcanbnn_pose_t poses[BATCH];
    if (!codes || !names) die("map build", PCANBNN_ERR_OUT_OF_MEMORY);
    unsigned long long rng = SEED + 2;
    for (size_t first = 0; first < n_images; first += BATCH) {
        size_t n = n_images - first < BATCH ? n_images - first : BATCH;
        off[0] = 0;
        for (size_t i = 0; i < n; i++) {
            for (unsigned p = 0; p < CODES; p++) codes[i * CODES + p] = map_code(first + i, p);
            off[i + 1] = (uint32_t)((i + 1) * CODES);
            /* names as a data set's image paths are, about 20 bytes */
            snprintf(names + i * 32, 32, "views/t%zu_%06zu.png", (first + i) % 3, first + i);
            name_ptr[i] = names + i * 32;
            poses[i] = (pcanbnn_pose_t){(double)(bench_rand64(&rng) % 100000) / 100,
                                            (double)(bench_rand64(&rng) % 100000) / 100,
                                            (double)(bench_rand64(&rng) % 36000) / 100, (int32_t)((first + i) % 3), 0};
        }
        if ((st = pcanbnn_map_add_codes(map, codes, off, n, name_ptr, poses))) die("map add", st);
    }
    if ((st = pcanbnn_map_save(map, path))) die("map save", st);
    pcanbnn_map_destroy(map);
    free(codes);
    free(names);
}

typedef struct {
    pcanbnn_context_t *ctx;
    const char *path;
} load_arg_t;

static void load_once(void *p)
{
    load_arg_t *a = p;
    pcanbnn_map_t *map;
    pcanbnn_status_t st = pcanbnn_map_load(&map, a->ctx, a->path);
    if (st) die("map load", st);
    pcanbnn_map_destroy(map);
}

int main(int argc, char **argv)
{
    if (argc == 5 && !strcmp(argv[1], "--serve")) return serve(argv[2], atoi(argv[3]), atoi(argv[4]));
    bench_opts_t o;
    bench_parse(&o, argc, argv, "");
    bench_begin(&o);

    /* the build folder: where this program is */
    char self[PATH_MAX], build[PATH_MAX];
    if (strchr(argv[0], '/')) {
        snprintf(self, sizeof self, "%s", argv[0]);
    } else { /* found through PATH: ask the kernel */
        ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
        self[n > 0 ? n : 0] = '\0';
    }
    snprintf(build, sizeof build, "%s", dirname(self)); /* dirname may return static storage: copy */
    char tmpdir[PATH_MAX];
    snprintf(tmpdir, sizeof tmpdir, "%s/pcanbnn-bench-core-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(tmpdir)) {
        fprintf(stderr, "bench_core: cannot make a folder in %s: %s\n", tmpdir, strerror(errno));
        return 1;
    }
    sizes(build, tmpdir);

    size_t n_images = o.quick ? 10000 : 100000;
    int n_queries = o.quick ? 100 : 200;
    char map_path[PATH_MAX + 16];
    snprintf(map_path, sizeof map_path, "%s/bench.map", tmpdir);
    pcanbnn_context_t *ctx;
    pcanbnn_status_t st;
    if ((st = pcanbnn_context_create(&ctx, PCANBNN_BACKEND_HOST, NULL))) die("context", st);
    build_map(ctx, n_images, map_path);
    long long file_bytes = file_size(map_path);

    load_arg_t la = {ctx, map_path};
    double load_s = bench_median(load_once, &la, o.runs);
    pcanbnn_map_t *map;
    pcanbnn_map_info_t info;
    if ((st = pcanbnn_map_load(&map, ctx, map_path)) || (st = pcanbnn_map_info(map, &info))) die("map info", st);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    bench_result_begin("load", "host");
    bench_kv_int("images", (long long)n_images);
    bench_kv_int("bits", BITS);
    bench_kv_int("codes_per_image", CODES);
    bench_kv_int("inverted", info.inverted);
    bench_kv_int("file_bytes", file_bytes);
    bench_kv_num("median_s", load_s);
    bench_kv_int("runs", o.runs);
    bench_result_end();

    /* serve in a fresh process */
    int fds[2];
    if (pipe(fds) != 0) {
        perror("bench_core: pipe");
        return 1;
    }
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        char fd_arg[16], nq_arg[16];
        snprintf(fd_arg, sizeof fd_arg, "%d", fds[1]);
        snprintf(nq_arg, sizeof nq_arg, "%d", n_queries);
        execl("/proc/self/exe", argv[0], "--serve", map_path, fd_arg, nq_arg, (char *)NULL);
        _exit(127);
    }
    close(fds[1]);
    char msg[256] = "";
    ssize_t got = pid > 0 ? read(fds[0], msg, sizeof msg - 1) : -1;
    close(fds[0]);
    int status = 0;
    if (pid > 0) waitpid(pid, &status, 0);
    long long base = 0, peak = 0;
    double med = 0, p99 = 0;
    char path[32] = "";
    if (got <= 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0 ||
        sscanf(msg, "%lld %lld %lg %lg %31s", &base, &peak, &med, &p99, path) != 5) {
        fprintf(stderr, "bench_core: the serving process failed (exit status %d)\n",
                WIFEXITED(status) ? WEXITSTATUS(status) : -1);
        unlink(map_path);
        rmdir(tmpdir);
        return 1;
    }
    bench_result_begin("query", path);
    bench_kv_int("images", (long long)n_images);
    bench_kv_int("bits", BITS);
    bench_kv_int("codes", CODES);
    bench_kv_int("k", K);
    bench_kv_int("queries", n_queries);
    bench_kv_num("median_s", med);
    bench_kv_int("runs", n_queries);
    bench_kv_num("latency_ms", 1e3 * med);
    bench_kv_num("p99_ms", 1e3 * p99);
    bench_result_end();
    bench_result_begin("memory", "host");
    bench_kv_int("images", (long long)n_images);
    bench_kv_int("bits", BITS);
    bench_kv_int("rss_base_bytes", base);
    bench_kv_int("rss_peak_bytes", peak);
    bench_kv_int("rss_serving_bytes", peak - base);
    bench_kv_num("bytes_per_image", (double)info.bytes / (double)n_images);
    bench_kv_num("file_bytes_per_image", (double)file_bytes / (double)n_images);
    bench_result_end();
    bench_end();

    unlink(map_path);
    rmdir(tmpdir);
    return 0;
}
