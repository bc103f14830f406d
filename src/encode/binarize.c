/* binarize.c — what the core needs to know of the binarisers: their names and the shape of their rotation. */
#include "encode/binarize.h"

#include <string.h>

#include "core/error.h"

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

PCANBNN_API const char *pcanbnn_binarizer_name(pcanbnn_binarizer_t binarizer)
{
    switch (binarizer) {
    case PCANBNN_BINARIZER_ITQ: return "itq";
    case PCANBNN_BINARIZER_SRP: return "srp";
    case PCANBNN_BINARIZER_PCA_RR: return "pcarr";
    case PCANBNN_BINARIZER_PCA_SIGN: return "pcasign";
    }
    return NULL;
}

PCANBNN_API pcanbnn_status_t pcanbnn_binarizer_from_name(const char *name, pcanbnn_binarizer_t *out)
{
    ARG_CHECK(name && out, "pcanbnn_binarizer_from_name: NULL argument");
    static const pcanbnn_binarizer_t all[] = {PCANBNN_BINARIZER_ITQ, PCANBNN_BINARIZER_SRP, PCANBNN_BINARIZER_PCA_RR,
                                              PCANBNN_BINARIZER_PCA_SIGN};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (strcmp(name, pcanbnn_binarizer_name(all[i])) == 0) {
            *out = all[i];
            return PCANBNN_OK;
        }
    return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "unknown binarizer '%s' (expected itq, srp, pcarr or pcasign)",
                   name);
}
