/* vfc_matches.h — the `x1 y1 x2 y2` text format of putative matches (pcanbnn vfc --matches), internal parser. */
#ifndef PCANBNN_VFC_MATCHES_H
#define PCANBNN_VFC_MATCHES_H

#include <stddef.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Longest line accepted (characters, without the newline). */
#define VFC_MATCHES_MAX_LINE 4094
/* Parse text[0, len) (NUL bytes refused) into x1, x2 (n × 2 doubles each, malloc'ed; caller frees both).
 * Errors name `name` and the line. */
pcanbnn_status_t vfc_parse_matches(const char *name, const char *text, size_t len, double **x1, double **x2,
                                   size_t *n);

#ifdef __cplusplus
}
#endif

#endif
