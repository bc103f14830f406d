/* fuzz_matches.c — the `x1 y1 x2 y2` matches text of `pcanbnn vfc --matches` (vfc_parse_matches). */
#include "fuzz.h"

#include "vfc/vfc_matches.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    (void)fuzz_dir();
    double *x1 = NULL, *x2 = NULL;
    size_t n = 0;
    if (vfc_parse_matches("fuzz/matches.txt", (const char *)data, size, &x1, &x2, &n)) return 0;
    volatile double s = 0;
    for (size_t i = 0; i < 2 * n; i++) s += x1[i] + x2[i];
    free(x1);
    free(x2);
    return 0;
}
