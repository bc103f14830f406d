/* dense_avx512.c — the AVX-512 level of the dense host twin: the register tile of dense_tile.h on zmm vectors
 * with FMA, 12 rows × 32 columns (24 accumulators + 2 of 32 registers for the panel row). Runs only when
 * host_cpu_level() is avx512 (dense.c asks). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "host/dense_impl.h"

#if defined(__x86_64__)
/* The headers are in: from here on every function may use AVX-512 (the avx512 level of host/cpu.h). */
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512vpopcntdq,avx512bitalg,avx2,fma,popcnt,bmi2")
#define DT_VB 64
#define DT_MR 12
#define DT_KC HOST_DENSE_KC
#define DT_KERN host_dense_kern_avx512
#include "host/dense_tile.h"
#pragma GCC pop_options
#endif
