/* plot.h — PNG charts and image montages drawn with OpenCV, for the evaluation report (internal).
 * C interface over C++ (plot.cpp); every function catches all exceptions and maps them to a status. PNGs are
 * written atomically (temporary name, fsync, rename); a failed call leaves an existing file as it was. */
#ifndef PCANBNN_CV_PLOT_H
#define PCANBNN_CV_PLOT_H

#include <stddef.h>

#include "pcanbnn.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum plot_style {
    PLOT_LINE = 0,        /* solid polyline */
    PLOT_DASHED = 1,      /* dashed polyline (e.g. the chance level) */
    PLOT_MARKERS = 2,     /* filled dots only (scatter) */
    PLOT_LINE_MARKERS = 3 /* polyline with dots */
} plot_style_t;

/* One data series: n points (x[i], y[i]), borrowed. Non-finite points are skipped (a line breaks there).
 * color: 0xRRGGBB, or -1 for the palette colour of its index. */
typedef struct plot_series {
    const char *name; /* legend text; NULL or "" = not in the legend */
    const double *x;
    const double *y;
    size_t n;
    plot_style_t style;
    int color;
} plot_series_t;

/* Axes and canvas. A range with lo ≥ hi is taken from the data (with a 5 % margin, or [0, 1] without data). */
typedef struct plot_chart {
    int width, height; /* pixels, 200 .. 8000 */
    const char *title, *xlabel, *ylabel;
    double xmin, xmax, ymin, ymax;
    int legend; /* 0 none, 1 lower right (default placement for rising curves), 2 upper left */
} plot_chart_t;

/* Draw the series into a chart with axes, ticks, tick labels, axis labels, a title and a legend; write a PNG.
 * The path's folder must exist (else PCANBNN_ERR_IO naming the path). */
pcanbnn_status_t plot_lines(const char *png_path, const plot_chart_t *chart, const plot_series_t *series,
                            size_t n_series);

/* A grid montage: n image files (borrowed paths; a NULL or unreadable entry becomes a grey cell marked
 * "missing") scaled to cell_w × cell_h (aspect kept), `cols` per row, each with its caption (captions may be NULL,
 * or have NULL entries) under it, and an optional title above. */
pcanbnn_status_t plot_montage(const char *png_path, const char *title, const char *const *images,
                              const char *const *captions, size_t n, int cols, int cell_w, int cell_h);

/* Size and the variance of the grey values of a PNG (for tests and sanity checks). */
pcanbnn_status_t plot_png_stats(const char *png_path, int *width, int *height, double *variance);

#ifdef __cplusplus
}
#endif

#endif
