/* option.h — the keyed-options convention shared by every configurable object (docs/layers.md, "Options"):
 * each object keeps a table of its keys (pinned number, name as the CLI spells it, widest bounds, integral or
 * real); set_option checks a value against the table, and the object's own bounds when they depend on the
 * instance, here, so that every object refuses bad values with the same message. */
#ifndef PCANBNN_OPTION_H
#define PCANBNN_OPTION_H

#include <stddef.h>

#include "pcanbnn/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest magnitude of an option bound: every integer up to it is exact in a double. */
#define OPT_MAX_BOUND 9007199254740992.0 /* 2^53 */

typedef struct opt_key {
    int key;          /* the PCANBNN_<OBJECT>_OPT_<NAME> value */
    const char *name; /* lower-case name ("threads", "max_aspect") */
    double lo, hi;    /* widest valid closed range (an instance may narrow it) */
    int integral;     /* 1: only integral values */
} opt_key_t;

/* The entry of `key` in keys[0 .. n), or NULL. */
const opt_key_t *opt_find(const opt_key_t *keys, size_t n, int key);
/* INVALID_ARGUMENT "<object> option: unknown key <key>". */
pcanbnn_status_t opt_unknown(const char *object, int key);
/* Check value for key k against [lo, hi] (the instance's bounds): finite, integral where the key is, in range.
 * INVALID_ARGUMENT naming the object, the key's name and number, the value and the range. */
pcanbnn_status_t opt_check(const char *object, const opt_key_t *k, double value, double lo, double hi);
/* Store lo and hi into the outputs of an _option_bounds call (either may be NULL). */
void opt_bounds_out(double lo, double hi, double *min_value, double *max_value);

/* The text -> enum half of a pcanbnn_<enum>_from_name: names[v] is the name of value v (0 <= v < n; NULL where
 * no value). *out = the value named `name`; else INVALID_ARGUMENT "unknown <what> 'name' (expected a, b or c)". */
pcanbnn_status_t opt_enum_from_name(const char *what, const char *const *names, size_t n, const char *name,
                                    int *out);
/* names[v] for 0 <= v < n, else NULL. */
const char *opt_enum_name(const char *const *names, size_t n, int value);

#ifdef __cplusplus
}
#endif

#endif
