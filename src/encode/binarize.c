/* binarize.c — what the core needs to know of the binarisers: their names and the shape of their rotation. */
#include "encode/binarize.h"

#include <string.h>

#include "core/error.h"
#include "core/option.h"

size_t enc_binarizer_rows(pcanbnn_binarizer_t kind, size_t d, unsigned b)
{
    if (b < 1 || b > 64 || d < 1) return 0;
    switch (kind) {
    case PCANBNN_BINARIZER_SRP: return d;
    case PCANBNN_BINARIZER_ITQ:
    case PCANBNN_BINARIZER_PCA_RR:
    case PCANBNN_BINARIZER_PCA_SIGN: return b <= d ? b : 0;
    }
    return 0;
}

static const char *const BINARIZER_NAMES[] = {"itq", "srp", "pcarr", "pcasign"};

PCANBNN_API const char *pcanbnn_binarizer_name(pcanbnn_binarizer_t binarizer)
{
    return opt_enum_name(BINARIZER_NAMES, 4, (int)binarizer);
}

PCANBNN_API pcanbnn_status_t pcanbnn_binarizer_from_name(pcanbnn_binarizer_t *out, const char *name)
{
    int v = 0;
    pcanbnn_status_t st = opt_enum_from_name("binarizer", BINARIZER_NAMES, 4, name, &v);
    if (!st) *out = (pcanbnn_binarizer_t)v;
    return st;
}
