/* backend.c — the create-failure tail shared by the compute objects (capi/backend.h). */
#include "capi/backend.h"

#include <stdio.h>

pcanbnn_status_t capi_failed(pcanbnn_status_t st, void *obj, const char *fmt, ...)
{
    char what[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    free(obj);
    return err_prefix(st, "%s", what);
}
