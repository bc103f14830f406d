/* error.h — status + per-thread detail helpers used by every module, and the log sink.
 * Usage: `return err_set(PCANBNN_ERR_FORMAT, "%s:%zu: field 'x': expected a number, got '%s'", path, line, s);` */
#ifndef PCANBNN_ERROR_H
#define PCANBNN_ERROR_H

#include "pcanbnn/core.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define ERR_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define ERR_PRINTF(a, b)
#endif

/* Record `fmt` as the calling thread's error detail and return `status` (so callers can `return err_set(...)`). */
pcanbnn_status_t err_set(pcanbnn_status_t status, const char *fmt, ...) ERR_PRINTF(2, 3);
/* Prefix the current detail with "prefix: " (adds context on the way up), return `status`. */
pcanbnn_status_t err_prefix(pcanbnn_status_t status, const char *fmt, ...) ERR_PRINTF(2, 3);
/* Send one line to the log sink (stderr by default for WARN and ERROR). */
void log_msg(pcanbnn_log_level_t level, const char *fmt, ...) ERR_PRINTF(2, 3);

/* Argument check: fails the enclosing function with INVALID_ARGUMENT and a detail naming the argument. */
#define ARG_CHECK(cond, ...)                                                   \
    do {                                                                       \
        if (!(cond)) return err_set(PCANBNN_ERR_INVALID_ARGUMENT, __VA_ARGS__); \
    } while (0)

#ifdef __cplusplus
}
#endif

#endif
