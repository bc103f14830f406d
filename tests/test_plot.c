/* test_plot.c — the OpenCV chart and montage writer: PNGs exist with the requested size, are not blank (grey-value
 * variance), a chart without data still draws its axes, and bad paths or arguments are clear errors. */
#define _DEFAULT_SOURCE /* mkdtemp */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "support.h"

#include "cv/plot.h"

static char dir[256];

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/test_plot.XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    return test_rm_rf(dir);
}

static void test_line_chart(void **state)
{
    (void)state;
    enum { N = 100 };
    double x[N], y1[N], y2[N], ch[N];
    for (int i = 0; i < N; i++) {
        x[i] = i + 1;
        y1[i] = 1 - exp(-(i + 1) / 10.0);
        y2[i] = sqrt((i + 1) / 100.0);
        ch[i] = (i + 1) / 100.0;
    }
    y2[40] = NAN; /* a gap */
    plot_series_t s[3] = {
        {"bodw20", x, y1, N, PLOT_LINE, -1},
        {"dcnn", x, y2, N, PLOT_LINE_MARKERS, -1},
        {"chance", x, ch, N, PLOT_DASHED, 0x808080},
    };
    plot_chart_t c = {800, 600, "band 0-20 %", "x (top of the list)", "recognition rate", 0, 100, 0, 1, 1};
    char path[320];
    snprintf(path, sizeof path, "%s/band.png", dir);
    assert_int_equal(plot_lines(path, &c, s, 3), PCANBNN_OK);
    int w = 0, h = 0;
    double var = 0;
    assert_int_equal(plot_png_stats(path, &w, &h, &var), PCANBNN_OK);
    assert_int_equal(w, 800);
    assert_int_equal(h, 600);
    assert_true(var > 50.0);

    /* scatter with automatic ranges, no title, legend upper left */
    plot_series_t sc = {"VFC", y1, y2, N, PLOT_MARKERS, -1};
    plot_chart_t c2 = {640, 480, NULL, "true overlap", "VFC inliers", 0, 0, 0, 0, 2};
    snprintf(path, sizeof path, "%s/scatter.png", dir);
    assert_int_equal(plot_lines(path, &c2, &sc, 1), PCANBNN_OK);
    assert_int_equal(plot_png_stats(path, &w, &h, &var), PCANBNN_OK);
    assert_int_equal(w, 640);
    assert_int_equal(h, 480);
    assert_true(var > 20.0);

    /* no series at all: the axes alone are not blank */
    snprintf(path, sizeof path, "%s/empty.png", dir);
    assert_int_equal(plot_lines(path, &c2, NULL, 0), PCANBNN_OK);
    assert_int_equal(plot_png_stats(path, &w, &h, &var), PCANBNN_OK);
    assert_true(var > 1.0);
}

static void test_bad_paths_and_args(void **state)
{
    (void)state;
    double x[2] = {0, 1}, y[2] = {0, 1};
    plot_series_t s = {"a", x, y, 2, PLOT_LINE, -1};
    plot_chart_t c = {400, 300, "t", "x", "y", 0, 0, 0, 0, 1};
    char path[320];
    snprintf(path, sizeof path, "%s/no/such/dir/p.png", dir);
    assert_int_equal(plot_lines(path, &c, &s, 1), PCANBNN_ERR_IO);
    assert_non_null(strstr(pcanbnn_last_error(), "no/such/dir"));
    assert_int_equal(access(path, F_OK), -1);
    c.width = 10;
    snprintf(path, sizeof path, "%s/small.png", dir);
    assert_int_equal(plot_lines(path, &c, &s, 1), PCANBNN_ERR_INVALID_ARGUMENT);
    plot_series_t bad = {"a", NULL, y, 2, PLOT_LINE, -1};
    c.width = 400;
    assert_int_equal(plot_lines(path, &c, &bad, 1), PCANBNN_ERR_INVALID_ARGUMENT);
    int w, h;
    double var;
    assert_int_equal(plot_png_stats(path, &w, &h, &var), PCANBNN_ERR_NOT_FOUND);
}

static void test_montage(void **state)
{
    (void)state;
    /* two source images drawn by the chart writer itself, one missing entry */
    double x[3] = {0, 1, 2}, y[3] = {0, 2, 1};
    plot_series_t s = {"a", x, y, 3, PLOT_LINE, -1};
    plot_chart_t c = {320, 240, "img", "x", "y", 0, 0, 0, 0, 0};
    char a[320], b[320], out[320], missing[320];
    snprintf(a, sizeof a, "%s/a.png", dir);
    snprintf(b, sizeof b, "%s/b.png", dir);
    snprintf(missing, sizeof missing, "%s/missing.png", dir);
    assert_int_equal(plot_lines(a, &c, &s, 1), PCANBNN_OK);
    assert_int_equal(plot_lines(b, &c, &s, 1), PCANBNN_OK);
    const char *imgs[4] = {a, b, missing, a};
    const char *caps[4] = {"task 1 query", "relevant\nO = 12, rank 3.5", NULL, "task 2 query"};
    snprintf(out, sizeof out, "%s/montage.png", dir);
    assert_int_equal(plot_montage(out, "sample tasks", imgs, caps, 4, 2, 200, 150), PCANBNN_OK);
    int w = 0, h = 0;
    double var = 0;
    assert_int_equal(plot_png_stats(out, &w, &h, &var), PCANBNN_OK);
    assert_int_equal(w, 2 * (200 + 6) + 6); /* cols × (cell + pad) + pad */
    assert_true(h > 2 * 150);
    assert_true(var > 50.0);
    snprintf(out, sizeof out, "%s/nodir/m.png", dir);
    assert_int_equal(plot_montage(out, NULL, imgs, caps, 4, 2, 200, 150), PCANBNN_ERR_IO);
    assert_int_equal(plot_montage(out, NULL, imgs, caps, 4, 0, 200, 150), PCANBNN_ERR_INVALID_ARGUMENT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_line_chart),
        cmocka_unit_test(test_bad_paths_and_args),
        cmocka_unit_test(test_montage),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
