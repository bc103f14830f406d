/* dataset.h — the posed-image dataset object and its readers/writer, plus viewing-area geometry (internal).
 * The object is a growable array of views; image paths are owned strings. Readers build a complete dataset
 * and hand it over only on success (nothing half-read escapes). */
#ifndef PCANBNN_DATASET_H
#define PCANBNN_DATASET_H

#include <stddef.h>

#include "pcanbnn/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ds_view {
    char *image; /* owned */
    double x, y, heading_deg;
    int traversal;
} ds_view_t;

struct pcanbnn_dataset {
    ds_view_t *v;
    size_t n, cap;
};

/* Check that every image exists (regular file), unless flags has PCANBNN_DATASET_NO_IMAGE_CHECK.
 * `source` names the file the views came from (for the message). */
pcanbnn_status_t ds_check_images(const pcanbnn_dataset_t *ds, const char *source, unsigned flags);

/* "dir/name" into a new string (name unchanged if absolute or dir empty); NULL on OOM. */
char *ds_path_join(const char *dir, const char *name);
/* The folder part of path ("." when none), new string; NULL on OOM. */
char *ds_path_dir(const char *path);

/* Parse a whole field as a finite double; 0 on success. */
int ds_parse_double(const char *s, double *out);
/* Parse a whole field as an int in [lo, hi]; 0 on success. */
int ds_parse_int(const char *s, long lo, long hi, long *out);

/* Next line of a NUL-terminated text buffer, cut in place (trailing '\r' removed); NULL at the end.
 * *lineno counts lines from 1. */
char *ds_next_line(char **cursor, size_t *lineno);
/* Split a line in place at blanks (spaces/tabs) into at most max tokens; returns the count (max + 1 if more). */
int ds_split_blanks(char *line, char **tok, int max);

/* Shortest "%.{15,16,17}g" text of v that reads back as exactly v. buf ≥ 32 bytes. */
void ds_format_double(char *buf, size_t size, double v);

/* Geometry: heading in degrees wrapped to [0, 360). */
double geo_wrap360(double deg);
/* Strict overlap of two triangles (6 doubles each, any orientation): 1 if they share interior points. */
int geo_triangles_overlap(const double a[6], const double b[6]);

#ifdef __cplusplus
}
#endif

#endif
