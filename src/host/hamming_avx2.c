/* hamming_avx2.c — the AVX2 level of the Hamming host twin: the generic bit-sliced scheme (ham_sliced.h) on
 * 256-lane ymm planes, for every code length. AVX2 has no vector popcount; counting bit planes costs about two
 * logic instructions per plane and lane group of 256, against ~8 per 8 pairs for a vpshufb nibble-table popcount
 * of 32-bit lanes (measured on an AVX2-only EPYC: see bench/kernels_hamming.c). Runs only when host_cpu_level()
 * is avx2 (hamming.c asks). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "host/ham_impl.h"

#if defined(__x86_64__)
/* The headers are in: from here on every function may use AVX2 (the avx2 level of host/cpu.h). */
#pragma GCC push_options
#pragma GCC target("avx2,fma,popcnt,bmi2")

#define SLG_VW 8
#define SLG_ENTRY ham_avx2_sliced
#include "host/ham_sliced.h"

#pragma GCC pop_options
#endif
