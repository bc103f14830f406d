/* project_avx512.c — the AVX-512 level of the projector host twin: project_tile.h on zmm vectors, 8 rows × 32
 * columns (16 accumulators). Runs only when host_cpu_level() is avx512 (project.c asks). */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "host/project_impl.h"

#if defined(__x86_64__)
/* The headers are in: from here on every function may use AVX-512 (the avx512 level of host/cpu.h). */
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512vpopcntdq,avx512bitalg,avx2,fma,popcnt,bmi2")
#define PT_VB 64
#define PT_MR 8
#define PT_KERN host_project_kern_avx512
#include "host/project_tile.h"
#pragma GCC pop_options
#endif
