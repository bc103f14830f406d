/* bench_kernels.c — the three kernels side by side with their references, in one run:
 * dense (OpenCL vs host vs OpenBLAS), project (OpenCL vs host vs OpenBLAS), hamming (OpenCL vs host vs scalar).
 * usage: bench_kernels [--quick] [--json] [--runs N] [--only dense|project|hamming] */
#include <stdio.h>
#include <string.h>

#include "common.h"

void bench_kernels_dense(const bench_opts_t *o);
void bench_kernels_project(const bench_opts_t *o);
void bench_kernels_hamming(const bench_opts_t *o);

int main(int argc, char **argv)
{
    const char *only = NULL;
    char *rest[64];
    int n = 0;
    for (int i = 0; i < argc && n < 63; i++) {
        if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
        else rest[n++] = argv[i];
    }
    rest[n] = NULL;
    bench_opts_t o;
    bench_parse(&o, n, rest, " [--only dense|project|hamming]");
    bench_begin(&o);
    if (!only || !strcmp(only, "dense")) bench_kernels_dense(&o);
    if (!only || !strcmp(only, "project")) bench_kernels_project(&o);
    if (!only || !strcmp(only, "hamming")) bench_kernels_hamming(&o);
    bench_end();
    return 0;
}
