/* cpu.h — run-time choice of the instruction-set level used by the host twins (src/host/), internal.
 *
 * The library is built for the baseline of its target (x86-64 or armv8-a); the faster paths are compiled with
 * GCC target attributes (x86: the _avx2.c and _avx512.c files here) or need nothing beyond the baseline (aarch64 NEON),
 * and this module decides once per process which of them may run:
 *
 *   x86-64:  portable  (SSE2, the baseline)
 *            avx2      AVX2 + FMA + POPCNT + BMI2
 *            avx512    AVX-512 F, BW, VL, VPOPCNTDQ and BITALG (Ice Lake and later; Skylake-X gets avx2)
 *   aarch64: portable  (plain C loops), neon
 *   others:  portable
 *
 * The best supported level is used unless PCANBNN_HOST_ISA=portable|avx2|avx512|neon asks for another; a level the
 * CPU lacks, or an unknown name, falls back to the best supported one with one warning through log_msg (never an
 * illegal instruction). Objects (host_dense_t, host_project_t, host_hamming_t) record the level they were built
 * for, so a later change of level (host_cpu_force, from tests and benchmarks) affects only objects made after it. */
#ifndef PCANBNN_HOST_CPU_H
#define PCANBNN_HOST_CPU_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum host_isa {
    HOST_ISA_PORTABLE = 0,
    HOST_ISA_AVX2 = 1,
    HOST_ISA_AVX512 = 2,
    HOST_ISA_NEON = 3,
    HOST_ISA_COUNT = 4
} host_isa_t;

/* The level in use now (detected on first use, thread-safe). */
host_isa_t host_cpu_level(void);
/* Name of the level in use ("portable", "avx2", "avx512", "neon"), for `pcanbnn info`. */
const char *host_cpu_level_name(void);
/* Name of any level (NULL for a value out of range). */
const char *host_cpu_isa_name(host_isa_t level);
/* 1 when this CPU (and this build) can run `level`. */
int host_cpu_supported(host_isa_t level);
/* The best level this CPU supports. */
host_isa_t host_cpu_best(void);
/* Use `level` from now on (an unsupported one gives the best supported level, silently: tests ask for levels
 * in turn and check host_cpu_supported first). Returns the level in use before the call. */
host_isa_t host_cpu_force(host_isa_t level);

#ifdef __cplusplus
}
#endif

#endif
