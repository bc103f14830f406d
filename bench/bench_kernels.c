/* bench_kernels.c — the three kernels side by side with their references, in one run:
 * dense (OpenCL vs host vs OpenBLAS), project (OpenCL vs host vs OpenBLAS), hamming (OpenCL vs host vs scalar).
 * The host side runs once per instruction-set level the CPU supports (src/host/cpu.h), as backend "host-LEVEL"
 * (e.g. "host-avx2") with a "level" field, so that an AVX-512 machine also measures its AVX2 and portable paths.
 * usage: bench_kernels [--quick] [--json] [--runs N] [--only dense|project|hamming] [--levels L1,L2,...] */
#include <stdio.h>
#include <string.h>

#include "common.h"
#include "host/cpu.h"

void bench_kernels_dense(const bench_opts_t *o);
void bench_kernels_project(const bench_opts_t *o);
void bench_kernels_hamming(const bench_opts_t *o);
int bench_kernels_levels(host_isa_t *out);

static const char *levels_arg; /* --levels: comma-separated names; NULL = every supported level */

/* The host levels to measure, in the order portable, avx2, avx512, neon; unsupported or unknown names are left
 * out with a message. Returns the count. */
int bench_kernels_levels(host_isa_t *out)
{
    int n = 0;
    for (int l = 0; l < HOST_ISA_COUNT; l++) {
        if (!host_cpu_supported((host_isa_t)l)) continue;
        if (levels_arg) {
            const char *name = host_cpu_isa_name((host_isa_t)l), *p = levels_arg;
            const size_t len = strlen(name);
            int hit = 0;
            while (*p && !hit) {
                const char *e = strchr(p, ',');
                const size_t pl = e ? (size_t)(e - p) : strlen(p);
                hit = pl == len && !strncmp(p, name, len);
                p += pl + (e != NULL);
            }
            if (!hit) continue;
        }
        out[n++] = (host_isa_t)l;
    }
    return n;
}

int main(int argc, char **argv)
{
    const char *only = NULL;
    char *rest[64];
    int n = 0;
    for (int i = 0; i < argc && n < 63; i++) {
        if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
        else if (!strcmp(argv[i], "--levels") && i + 1 < argc) levels_arg = argv[++i];
        else rest[n++] = argv[i];
    }
    rest[n] = NULL;
    bench_opts_t o;
    bench_parse(&o, n, rest, " [--only dense|project|hamming] [--levels portable,avx2,avx512,neon]");
    bench_begin(&o);
    {
        host_isa_t lv[HOST_ISA_COUNT];
        const int nl = bench_kernels_levels(lv);
        if (!o.json) {
            printf("host levels:");
            for (int i = 0; i < nl; i++) printf(" %s", host_cpu_isa_name(lv[i]));
            printf(" (best %s)\n", host_cpu_isa_name(host_cpu_best()));
        }
    }
    if (!only || !strcmp(only, "dense")) bench_kernels_dense(&o);
    if (!only || !strcmp(only, "project")) bench_kernels_project(&o);
    if (!only || !strcmp(only, "hamming")) bench_kernels_hamming(&o);
    bench_end();
    return 0;
}
