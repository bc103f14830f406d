/* common.c — bench support: options, medians, machine record and result printing. */
#define _GNU_SOURCE
#include "common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "pcanbnn.h"

static const bench_opts_t *cur;
static int n_results;
static int n_fields;
static char line[4096];

void bench_parse(bench_opts_t *o, int argc, char **argv, const char *usage_extra)
{
    o->quick = 0;
    o->json = 0;
    o->runs = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) o->quick = 1;
        else if (!strcmp(argv[i], "--json")) o->json = 1;
        else if (!strcmp(argv[i], "--runs") && i + 1 < argc) o->runs = atoi(argv[++i]);
        else {
            fprintf(stderr, "usage: %s [--quick] [--json] [--runs N]%s\n", argv[0], usage_extra ? usage_extra : "");
            exit(strcmp(argv[i], "--help") ? 2 : 0);
        }
    }
    if (o->runs < 5) o->runs = o->quick ? 5 : 7;
}

double bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double bench_cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double bench_median(void (*fn)(void *), void *arg, int runs)
{
    double t[64];
    if (runs > 64) runs = 64;
    if (runs < 1) runs = 1;
    fn(arg); /* warm-up */
    for (int i = 0; i < runs; i++) {
        double t0 = bench_now();
        fn(arg);
        t[i] = bench_now() - t0;
    }
    qsort(t, (size_t)runs, sizeof t[0], cmp_double);
    return runs % 2 ? t[runs / 2] : 0.5 * (t[runs / 2 - 1] + t[runs / 2]);
}

double bench_median_cpu(void (*fn)(void *), void *arg, int runs, double *cpu_s)
{
    double w[64], cp[64];
    if (runs > 64) runs = 64;
    if (runs < 1) runs = 1;
    fn(arg); /* warm-up */
    for (int i = 0; i < runs; i++) {
        double t0 = bench_now(), c0 = bench_cpu_now();
        fn(arg);
        cp[i] = bench_cpu_now() - c0;
        w[i] = bench_now() - t0;
    }
    qsort(w, (size_t)runs, sizeof w[0], cmp_double);
    qsort(cp, (size_t)runs, sizeof cp[0], cmp_double);
    *cpu_s = cp[runs / 2];
    return w[runs / 2];
}

static void cpu_model(char *buf, size_t n)
{
    snprintf(buf, n, "unknown");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f) return;
    char l[512];
    while (fgets(l, sizeof l, f)) {
        if (!strncmp(l, "model name", 10)) {
            char *p = strchr(l, ':');
            if (p) {
                p += 2;
                p[strcspn(p, "\n")] = 0;
                snprintf(buf, n, "%s", p);
            }
            break;
        }
    }
    fclose(f);
}

void bench_begin(const bench_opts_t *o)
{
    struct utsname u;
    char cpu[256];
    cur = o;
    n_results = 0;
    uname(&u);
    cpu_model(cpu, sizeof cpu);
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    if (o->json) {
        printf("{\"machine\": {\"cpu\": \"%s\", \"cores\": %ld, \"os\": \"%s %s\", \"arch\": \"%s\", "
               "\"pcanbnn\": \"%s\", \"quick\": %s, \"runs\": %d},\n \"results\": [\n",
               cpu, cores, u.sysname, u.release, u.machine, pcanbnn_version_string(), o->quick ? "true" : "false",
               o->runs);
    } else {
        printf("machine: %s, %ld cores, %s %s %s; pcanbnn %s; median of %d runs%s\n", cpu, cores, u.sysname,
               u.release, u.machine, pcanbnn_version_string(), o->runs, o->quick ? " (quick)" : "");
    }
    fflush(stdout);
}

static void field_sep(void)
{
    size_t l = strlen(line);
    if (n_fields++) snprintf(line + l, sizeof line - l, cur->json ? ", " : "  ");
}

void bench_result_begin(const char *bench, const char *backend)
{
    line[0] = 0;
    n_fields = 0;
    bench_kv_str("bench", bench);
    bench_kv_str("backend", backend);
}

void bench_kv_int(const char *key, long long v)
{
    field_sep();
    size_t l = strlen(line);
    snprintf(line + l, sizeof line - l, cur->json ? "\"%s\": %lld" : "%s=%lld", key, v);
}

void bench_kv_num(const char *key, double v)
{
    field_sep();
    size_t l = strlen(line);
    snprintf(line + l, sizeof line - l, cur->json ? "\"%s\": %.6g" : "%s=%.4g", key, v);
}

void bench_kv_str(const char *key, const char *v)
{
    field_sep();
    size_t l = strlen(line);
    snprintf(line + l, sizeof line - l, cur->json ? "\"%s\": \"%s\"" : "%s=%s", key, v);
}

void bench_result_end(void)
{
    if (cur->json) printf("%s  {%s}", n_results ? ",\n" : "", line);
    else printf("%s\n", line);
    n_results++;
    fflush(stdout);
}

void bench_end(void)
{
    if (cur->json) printf("\n]}\n");
}

unsigned long long bench_rand64(unsigned long long *s)
{
    unsigned long long z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void bench_fill_uniform(float *x, size_t n, unsigned seed, float lo, float hi)
{
    unsigned long long s = seed;
    for (size_t i = 0; i < n; i++) x[i] = lo + (hi - lo) * (float)((bench_rand64(&s) >> 40) * (1.0 / 16777216.0));
}
