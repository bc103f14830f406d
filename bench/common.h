/* common.h — shared support for bench programs: options, timing, medians, machine info, result output
 * following "Benchmark output" in docs/benchmarks.md: {"machine": {...}, "results": [ {...}, ... ]}. */
#ifndef PCANBNN_BENCH_COMMON_H
#define PCANBNN_BENCH_COMMON_H

#include <stddef.h>

typedef struct bench_opts {
    int quick; /* --quick: smaller cases, finish in under 30 s */
    int json;  /* --json: machine-readable output only on stdout */
    int runs;  /* repetitions per measurement (≥ 5), after one warm-up */
} bench_opts_t;

/* Parse --quick, --json, --runs N, --help. Unknown options: message + exit(2). */
void bench_parse(bench_opts_t *o, int argc, char **argv, const char *usage_extra);

double bench_now(void);     /* monotonic seconds */
double bench_cpu_now(void); /* process CPU seconds, all threads */

/* Time fn(arg) `runs` times after one warm-up; returns the median seconds, stores all in times (may be NULL). */
double bench_median(void (*fn)(void *), void *arg, int runs);

/* Like bench_median, and also the median process CPU seconds (all threads) per run into *cpu_s. Under load, wall
 * time measures the neighbours as much as the code, while work per CPU-second stays close to the per-core
 * throughput (spin-waiting threads count too, so it errs low). */
double bench_median_cpu(void (*fn)(void *), void *arg, int runs, double *cpu_s);

/* One result: a JSON object body built with bench_kv_* calls between bench_result_begin and bench_result_end.
 * In text mode the same fields are printed as one aligned line. */
void bench_begin(const bench_opts_t *o);     /* prints the machine record */
void bench_result_begin(const char *bench, const char *backend);
void bench_kv_int(const char *key, long long v);
void bench_kv_num(const char *key, double v);
void bench_kv_str(const char *key, const char *v);
void bench_result_end(void);
void bench_end(void);

/* Deterministic pseudo-random data. */
void bench_fill_uniform(float *x, size_t n, unsigned seed, float lo, float hi);
unsigned long long bench_rand64(unsigned long long *state);

#endif
