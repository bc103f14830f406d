/* option.c — table lookup and value checks of the keyed options (core/option.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "core/option.h"

const opt_key_t *opt_find(const opt_key_t *keys, size_t n, int key)
{
    for (size_t i = 0; i < n; i++)
        if (keys[i].key == key) return &keys[i];
    return NULL;
}

pcanbnn_status_t opt_unknown(const char *object, int key)
{
    return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s option: unknown key %d", object, key);
}

/* v in the shortest %g form that reads back as the same double (0.999, not 0.99899999999999999) */
static const char *num(char *buf, size_t size, double v)
{
    for (int prec = 6; prec <= 17; prec++) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) break;
    }
    return buf;
}

pcanbnn_status_t opt_check(const char *object, const opt_key_t *k, double value, double lo, double hi)
{
    char v[32], a[32], b[32];
    if (!isfinite(value))
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s option '%s' (key %d): value %g is not a finite number",
                       object, k->name, k->key, value);
    if (k->integral && value != floor(value))
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s option '%s' (key %d): value %s is not an integer", object,
                       k->name, k->key, num(v, sizeof v, value));
    if (value < lo || value > hi)
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "%s option '%s' (key %d): value %s outside [%s, %s]", object,
                       k->name, k->key, num(v, sizeof v, value), num(a, sizeof a, lo), num(b, sizeof b, hi));
    return PCANBNN_OK;
}

void opt_bounds_out(double lo, double hi, double *min_value, double *max_value)
{
    if (min_value) *min_value = lo;
    if (max_value) *max_value = hi;
}

pcanbnn_status_t opt_enum_from_name(const char *what, const char *const *names, size_t n, const char *name,
                                    int *out)
{
    ARG_CHECK(out && name, "%s from name: NULL argument", what);
    for (size_t i = 0; i < n; i++)
        if (names[i] && strcmp(names[i], name) == 0) {
            *out = (int)i;
            return PCANBNN_OK;
        }
    char list[512];
    size_t len = 0, shown = 0, total = 0;
    for (size_t i = 0; i < n; i++) total += names[i] != NULL;
    list[0] = 0;
    for (size_t i = 0; i < n && len < sizeof list; i++) {
        if (!names[i]) continue;
        shown++;
        const char *sep = shown == 1 ? "" : shown == total ? " or " : ", ";
        int w = snprintf(list + len, sizeof list - len, "%s%s", sep, names[i]);
        if (w < 0) break;
        len += (size_t)w;
    }
    return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "unknown %s '%s' (expected %s)", what, name, list);
}

const char *opt_enum_name(const char *const *names, size_t n, int value)
{
    return value >= 0 && (size_t)value < n ? names[value] : NULL;
}
