/* clock.h — the library's one wall clock for timing stages (internal): seconds on CLOCK_MONOTONIC, as a double.
 * Used by the tuner, the localizer's and the extractor's stage timings and the evaluation's. The including file
 * must expose POSIX clock_gettime (its _POSIX_C_SOURCE or _GNU_SOURCE, before any header). */
#ifndef PCANBNN_CORE_CLOCK_H
#define PCANBNN_CORE_CLOCK_H

#include <time.h>

static inline double clock_now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

#endif
