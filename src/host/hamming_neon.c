/* hamming_neon.c — the NEON level of the Hamming host twin on aarch64: the generic bit-sliced scheme
 * (ham_sliced.h) on 128-lane q-register planes, with BSL for the lane selects. NEON is part of armv8-a, so no
 * target switch is needed; host_cpu_level() still decides whether it runs (PCANBNN_HOST_ISA=portable picks the
 * plain popcount loop of hamming.c instead). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "host/ham_impl.h"

#if defined(__aarch64__) && defined(__ARM_NEON)
#include <arm_neon.h>

#define SLG_VW 4
#define SLG_ENTRY ham_neon_sliced
#define SLG_SEL(m, a, b) ((slg_v)vbslq_u32((uint32x4_t)(m), (uint32x4_t)(a), (uint32x4_t)(b)))
#include "host/ham_sliced.h"
#endif
