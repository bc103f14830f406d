/* cpu.c — detection and choice of the host twins' instruction-set level (see cpu.h). */
#include "host/cpu.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"

static const char *const isa_names[HOST_ISA_COUNT] = {"portable", "avx2", "avx512", "neon"};

static pthread_once_t detect_once = PTHREAD_ONCE_INIT;
static int supported[HOST_ISA_COUNT];
static host_isa_t best = HOST_ISA_PORTABLE;
/* The level in use; written by the one-time detection and by host_cpu_force, read by every object's init. */
static _Atomic int current = HOST_ISA_PORTABLE;

static void detect(void)
{
    supported[HOST_ISA_PORTABLE] = 1;
#if defined(__x86_64__) /* the AVX files are built for x86-64 only */
    /* __builtin_cpu_supports also checks that the OS saves the AVX / AVX-512 registers (XGETBV), so a level
     * reported here cannot fault. */
    __builtin_cpu_init();
    supported[HOST_ISA_AVX2] = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                               __builtin_cpu_supports("popcnt") && __builtin_cpu_supports("bmi2");
    supported[HOST_ISA_AVX512] = supported[HOST_ISA_AVX2] && __builtin_cpu_supports("avx512f") &&
                                 __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
                                 __builtin_cpu_supports("avx512vpopcntdq") &&
                                 __builtin_cpu_supports("avx512bitalg");
    best = supported[HOST_ISA_AVX512] ? HOST_ISA_AVX512 : supported[HOST_ISA_AVX2] ? HOST_ISA_AVX2 : HOST_ISA_PORTABLE;
#elif defined(__aarch64__) && defined(__ARM_NEON)
    supported[HOST_ISA_NEON] = 1; /* Advanced SIMD is part of armv8-a */
    best = HOST_ISA_NEON;
#endif
    host_isa_t use = best;
    const char *want = getenv("PCANBNN_HOST_ISA");
    if (want && *want) {
        int found = -1;
        for (int i = 0; i < HOST_ISA_COUNT; i++)
            if (!strcmp(want, isa_names[i])) found = i;
        if (found < 0)
            log_msg(PCANBNN_LOG_WARN, "PCANBNN_HOST_ISA=%s: unknown level (portable, avx2, avx512, neon); using %s",
                    want, isa_names[best]);
        else if (!supported[found])
            log_msg(PCANBNN_LOG_WARN, "PCANBNN_HOST_ISA=%s: not supported by this CPU or build; using %s", want,
                    isa_names[best]);
        else
            use = (host_isa_t)found;
    }
    atomic_store(&current, (int)use);
}

host_isa_t host_cpu_level(void)
{
    pthread_once(&detect_once, detect);
    return (host_isa_t)atomic_load(&current);
}

const char *host_cpu_isa_name(host_isa_t level)
{
    return (unsigned)level < HOST_ISA_COUNT ? isa_names[level] : NULL;
}

const char *host_cpu_level_name(void) { return isa_names[host_cpu_level()]; }

int host_cpu_supported(host_isa_t level)
{
    pthread_once(&detect_once, detect);
    return (unsigned)level < HOST_ISA_COUNT && supported[level];
}

host_isa_t host_cpu_best(void)
{
    pthread_once(&detect_once, detect);
    return best;
}

host_isa_t host_cpu_force(host_isa_t level)
{
    pthread_once(&detect_once, detect);
    const int use = (unsigned)level < HOST_ISA_COUNT && supported[level] ? (int)level : (int)best;
    return (host_isa_t)atomic_exchange(&current, use);
}
