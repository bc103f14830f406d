/* plot.cpp — OpenCV drawing of line/scatter charts and image montages (see plot.h). No exception leaves this
 * file: every extern "C" body runs inside plot_guard(). */
#include "core/cxx_guard.hpp"
#include "cv/plot.h"


#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fileio.h"
#include "cv/image_io.h"

namespace {

template <typename F> pcanbnn_status_t plot_guard(const char *what, F &&body)
{
    return cxx_guard("OpenCV", what, std::forward<F>(body));
}

const int FONT = cv::FONT_HERSHEY_SIMPLEX;

/* 16 well-separated colours (0xRRGGBB), enough for the 13 methods plus extras. */
const int PALETTE[16] = {0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728, 0x9467bd, 0x8c564b, 0xe377c2, 0x17becf,
                         0xbcbd22, 0x393b79, 0xad494a, 0x637939, 0x843c39, 0x7b4173, 0x3182bd, 0x636363};

cv::Scalar bgr(int rgb) { return cv::Scalar(rgb & 0xff, (rgb >> 8) & 0xff, (rgb >> 16) & 0xff); }

/* Ticks at multiples of a "nice" step (1, 2, 5 × 10^k) giving about `want` intervals over [lo, hi]. */
double nice_step(double lo, double hi, int want)
{
    double raw = (hi - lo) / want;
    if (!(raw > 0) || !std::isfinite(raw)) return 1.0;
    double p = std::pow(10.0, std::floor(std::log10(raw)));
    double m = raw / p;
    double s = m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10;
    return s * p;
}

std::string tick_label(double v, double step)
{
    char buf[64];
    if (std::fabs(v) < step * 1e-9) v = 0;
    int dec = step >= 1 ? 0 : (int)std::ceil(-std::log10(step) - 1e-9);
    if (dec > 6) dec = 6;
    std::snprintf(buf, sizeof buf, "%.*f", dec, v);
    return buf;
}

void text(cv::Mat &img, const std::string &s, cv::Point org, double scale, int thick = 1,
          cv::Scalar col = cv::Scalar(0, 0, 0))
{
    cv::putText(img, s, org, FONT, scale, col, thick, cv::LINE_AA);
}

cv::Size text_size(const std::string &s, double scale, int thick = 1)
{
    int base = 0;
    return cv::getTextSize(s, FONT, scale, thick, &base);
}

/* Text rotated by 90° counter-clockwise, its box centred on `centre`. */
void vtext(cv::Mat &img, const std::string &s, cv::Point centre, double scale)
{
    cv::Size ts = text_size(s, scale);
    cv::Mat strip(ts.height + 8, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    text(strip, s, cv::Point(2, ts.height + 3), scale);
    cv::Mat rot;
    cv::rotate(strip, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
    int x0 = centre.x - rot.cols / 2, y0 = centre.y - rot.rows / 2;
    cv::Rect dst(x0, y0, rot.cols, rot.rows);
    cv::Rect clip = dst & cv::Rect(0, 0, img.cols, img.rows);
    if (clip.area() <= 0) return;
    rot(cv::Rect(clip.x - x0, clip.y - y0, clip.width, clip.height)).copyTo(img(clip));
}

void dashed(cv::Mat &img, cv::Point2d a, cv::Point2d b, cv::Scalar col, int thick, double &phase)
{
    const double on = 8, period = 14;
    double len = std::hypot(b.x - a.x, b.y - a.y);
    if (len <= 0) return;
    double t = 0;
    while (t < len) {
        double in = std::fmod(phase, period);
        double seg = in < on ? on - in : period - in;
        double t2 = std::min(len, t + seg);
        if (in < on) {
            cv::Point2d p = a + (b - a) * (t / len), q = a + (b - a) * (t2 / len);
            cv::line(img, cv::Point((int)std::lround(p.x), (int)std::lround(p.y)),
                     cv::Point((int)std::lround(q.x), (int)std::lround(q.y)), col, thick, cv::LINE_AA);
        }
        phase += t2 - t;
        t = t2;
    }
}

pcanbnn_status_t write_png(const char *path, const cv::Mat &img)
{
    std::vector<uchar> png;
    if (!cv::imencode(".png", img, png)) return err_set(PCANBNN_ERR_BACKEND, "%s: PNG encoding failed", path);
    pcanbnn_status_t st = fio_write_file(path, png.data(), png.size());
    if (st) return err_prefix(st, "writing PNG %s", path);
    return PCANBNN_OK;
}

void data_range(const plot_series_t *s, size_t ns, bool want_x, double &lo, double &hi)
{
    lo = INFINITY;
    hi = -INFINITY;
    for (size_t k = 0; k < ns; k++)
        for (size_t i = 0; i < s[k].n; i++) {
            double v = want_x ? s[k].x[i] : s[k].y[i];
            if (!std::isfinite(v) || !std::isfinite(want_x ? s[k].y[i] : s[k].x[i])) continue;
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
    if (!(lo <= hi)) {
        lo = 0;
        hi = 1;
    } else if (lo == hi) {
        lo -= 0.5;
        hi += 0.5;
    } else {
        double m = 0.05 * (hi - lo);
        lo -= m;
        hi += m;
    }
}

pcanbnn_status_t draw_lines(const char *path, const plot_chart_t *c, const plot_series_t *s, size_t ns)
{
    const int W = c->width, H = c->height;
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    const double fs = std::max(0.35, std::min(W, H) / 1400.0); /* tick-label scale */
    const int left = (int)(80 * fs / 0.45), right = 20, top = c->title && *c->title ? (int)(45 * fs / 0.45) : 20;
    const int bottom = (int)(60 * fs / 0.45);
    cv::Rect area(left, top, W - left - right, H - top - bottom);
    if (area.width < 20 || area.height < 20)
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "plot %s: %d × %d canvas leaves no room for the plot", path, W,
                       H);

    double x0 = c->xmin, x1 = c->xmax, y0 = c->ymin, y1 = c->ymax;
    if (!(x0 < x1)) data_range(s, ns, true, x0, x1);
    if (!(y0 < y1)) data_range(s, ns, false, y0, y1);
    auto px = [&](double x) { return area.x + (x - x0) / (x1 - x0) * area.width; };
    auto py = [&](double y) { return area.y + area.height - (y - y0) / (y1 - y0) * area.height; };

    /* grid and ticks */
    const cv::Scalar grid(225, 225, 225), ink(0, 0, 0);
    double sx = nice_step(x0, x1, 8), sy = nice_step(y0, y1, 6);
    for (double v = std::ceil(x0 / sx - 1e-9) * sx; v <= x1 + sx * 1e-9; v += sx) {
        int X = (int)std::lround(px(v));
        cv::line(img, cv::Point(X, area.y), cv::Point(X, area.y + area.height), grid, 1);
        cv::line(img, cv::Point(X, area.y + area.height), cv::Point(X, area.y + area.height + 5), ink, 1);
        std::string l = tick_label(v, sx);
        cv::Size ts = text_size(l, fs);
        text(img, l, cv::Point(X - ts.width / 2, area.y + area.height + 8 + ts.height), fs);
    }
    for (double v = std::ceil(y0 / sy - 1e-9) * sy; v <= y1 + sy * 1e-9; v += sy) {
        int Y = (int)std::lround(py(v));
        cv::line(img, cv::Point(area.x, Y), cv::Point(area.x + area.width, Y), grid, 1);
        cv::line(img, cv::Point(area.x - 5, Y), cv::Point(area.x, Y), ink, 1);
        std::string l = tick_label(v, sy);
        cv::Size ts = text_size(l, fs);
        text(img, l, cv::Point(area.x - 8 - ts.width, Y + ts.height / 2), fs);
    }
    cv::rectangle(img, area, ink, 1);

    /* series, clipped to the plot area */
    cv::Mat plot = img(area);
    for (size_t k = 0; k < ns; k++) {
        const plot_series_t &se = s[k];
        cv::Scalar col = bgr(se.color >= 0 ? se.color : PALETTE[k % 16]);
        int thick = std::max(1, (int)std::lround(2 * fs / 0.45));
        double phase = 0;
        bool have = false;
        cv::Point2d prev;
        for (size_t i = 0; i < se.n; i++) {
            if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) {
                have = false;
                continue;
            }
            cv::Point2d p(px(se.x[i]) - area.x, py(se.y[i]) - area.y);
            if (se.style != PLOT_MARKERS && have) {
                cv::Point a((int)std::lround(prev.x), (int)std::lround(prev.y));
                cv::Point b((int)std::lround(p.x), (int)std::lround(p.y));
                if (cv::clipLine(cv::Size(plot.cols, plot.rows), a, b)) {
                    if (se.style == PLOT_DASHED)
                        dashed(plot, a, b, col, thick, phase);
                    else
                        cv::line(plot, a, b, col, thick, cv::LINE_AA);
                }
            }
            if (se.style == PLOT_MARKERS || se.style == PLOT_LINE_MARKERS) {
                cv::Point q((int)std::lround(p.x), (int)std::lround(p.y));
                if (q.x >= 0 && q.y >= 0 && q.x < plot.cols && q.y < plot.rows)
                    cv::circle(plot, q, std::max(2, thick + 1), col, cv::FILLED, cv::LINE_AA);
            }
            prev = p;
            have = true;
        }
    }

    /* labels and title */
    const double ls = fs * 1.15;
    if (c->xlabel && *c->xlabel) {
        cv::Size ts = text_size(c->xlabel, ls);
        text(img, c->xlabel, cv::Point(area.x + area.width / 2 - ts.width / 2, H - 10), ls);
    }
    if (c->ylabel && *c->ylabel) vtext(img, c->ylabel, cv::Point((int)(14 * fs / 0.45), area.y + area.height / 2), ls);
    if (c->title && *c->title) {
        cv::Size ts = text_size(c->title, ls * 1.1, 2);
        text(img, c->title, cv::Point(std::max(4, W / 2 - ts.width / 2), top / 2 + ts.height / 2), ls * 1.1, 2);
    }

    /* legend */
    if (c->legend) {
        int n_leg = 0, wmax = 0;
        for (size_t k = 0; k < ns; k++)
            if (s[k].name && *s[k].name) {
                n_leg++;
                wmax = std::max(wmax, text_size(s[k].name, fs).width);
            }
        if (n_leg) {
            int rowh = (int)(22 * fs / 0.45), bw = wmax + (int)(50 * fs / 0.45), bh = n_leg * rowh + 8;
            int bx = c->legend == 2 ? area.x + 10 : area.x + area.width - bw - 10;
            int by = c->legend == 2 ? area.y + 10 : area.y + area.height - bh - 10;
            cv::Rect box(bx, by, bw, bh);
            box &= cv::Rect(0, 0, W, H);
            img(box) = cv::Scalar(255, 255, 255);
            cv::rectangle(img, box, cv::Scalar(160, 160, 160), 1);
            int r = 0;
            for (size_t k = 0; k < ns; k++) {
                if (!s[k].name || !*s[k].name) continue;
                cv::Scalar col = bgr(s[k].color >= 0 ? s[k].color : PALETTE[k % 16]);
                int y = by + 4 + r * rowh + rowh / 2;
                int thick = std::max(1, (int)std::lround(2 * fs / 0.45));
                double phase = 0;
                if (s[k].style == PLOT_MARKERS)
                    cv::circle(img, cv::Point(bx + 20, y), thick + 2, col, cv::FILLED, cv::LINE_AA);
                else if (s[k].style == PLOT_DASHED)
                    dashed(img, cv::Point2d(bx + 6, y), cv::Point2d(bx + 36, y), col, thick, phase);
                else
                    cv::line(img, cv::Point(bx + 6, y), cv::Point(bx + 36, y), col, thick, cv::LINE_AA);
                text(img, s[k].name, cv::Point(bx + (int)(44 * fs / 0.45), y + text_size(s[k].name, fs).height / 2),
                     fs);
                r++;
            }
        }
    }
    return write_png(path, img);
}

/* A caption split at '\n' (at most 8 lines; the rest is dropped). A plain array rather than a std::vector, so
 * that no std template is instantiated here and exported from the shared library. */
struct caption_lines {
    std::string line[8];
    int n = 0;
};

caption_lines lines_of(const char *s)
{
    caption_lines out;
    if (!s) return out;
    const char *p = s;
    while (out.n < 8) {
        const char *e = std::strchr(p, '\n');
        out.line[out.n++].assign(p, e ? (size_t)(e - p) : std::strlen(p));
        if (!e) break;
        p = e + 1;
    }
    return out;
}

pcanbnn_status_t draw_montage(const char *path, const char *title, const char *const *images,
                              const char *const *captions, size_t n, int cols, int cw, int ch)
{
    const double fs = std::max(0.35, cw / 700.0);
    int cap_lines = 1;
    for (size_t i = 0; i < n && captions; i++) cap_lines = std::max(cap_lines, lines_of(captions[i]).n);
    const int lineh = (int)std::ceil(22 * fs / 0.45), pad = 6;
    const int cell_h = ch + cap_lines * lineh + pad;
    const int rows = (int)((n + cols - 1) / cols);
    const int top = title && *title ? (int)(36 * fs / 0.45) : 0;
    const int W = cols * (cw + pad) + pad, H = top + rows * (cell_h + pad) + pad;
    if ((double)W * H > 64e6)
        return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "montage %s: %d × %d pixels is too large", path, W, H);
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    if (top) {
        cv::Size ts = text_size(title, fs * 1.3, 2);
        text(img, title, cv::Point(std::max(4, W / 2 - ts.width / 2), top / 2 + ts.height / 2), fs * 1.3, 2);
    }
    for (size_t i = 0; i < n; i++) {
        int r = (int)(i / cols), c = (int)(i % cols);
        cv::Rect cell(pad + c * (cw + pad), top + pad + r * (cell_h + pad), cw, ch);
        cv::Mat im; /* a missing or unreadable image gets a grey "missing" cell, not an error */
        if (images[i] && cvio_decode(images[i], 3, im) != PCANBNN_OK) pcanbnn_clear_error();
        if (im.empty()) {
            img(cell) = cv::Scalar(200, 200, 200);
            text(img, "missing", cv::Point(cell.x + 8, cell.y + ch / 2), fs, 1, cv::Scalar(0, 0, 160));
        } else {
            double sc = std::min((double)cw / im.cols, (double)ch / im.rows);
            int w = std::max(1, (int)std::lround(im.cols * sc)), h = std::max(1, (int)std::lround(im.rows * sc));
            cv::Mat rs;
            cv::resize(im, rs, cv::Size(w, h), 0, 0, sc < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
            img(cell) = cv::Scalar(240, 240, 240);
            rs.copyTo(img(cv::Rect(cell.x + (cw - w) / 2, cell.y + (ch - h) / 2, w, h)));
        }
        if (captions && captions[i]) {
            caption_lines ls = lines_of(captions[i]);
            for (int k = 0; k < ls.n; k++)
                text(img, ls.line[k], cv::Point(cell.x + 2, cell.y + ch + (k + 1) * lineh - 4), fs);
        }
    }
    return write_png(path, img);
}

} // namespace

extern "C" pcanbnn_status_t plot_lines(const char *png_path, const plot_chart_t *chart, const plot_series_t *series,
                                       size_t n_series)
{
    ARG_CHECK(png_path && chart && (series || !n_series), "plot_lines: NULL argument");
    ARG_CHECK(chart->width >= 200 && chart->width <= 8000 && chart->height >= 200 && chart->height <= 8000,
              "plot_lines: canvas %d × %d (need 200 .. 8000 each)", chart->width, chart->height);
    for (size_t k = 0; k < n_series; k++)
        ARG_CHECK(series[k].n == 0 || (series[k].x && series[k].y), "plot_lines: series %zu: NULL data", k);
    return plot_guard(png_path, [&] { return draw_lines(png_path, chart, series, n_series); });
}

extern "C" pcanbnn_status_t plot_montage(const char *png_path, const char *title, const char *const *images,
                                         const char *const *captions, size_t n, int cols, int cell_w, int cell_h)
{
    ARG_CHECK(png_path && images && n > 0, "plot_montage: NULL argument or no images");
    ARG_CHECK(cols >= 1 && cell_w >= 16 && cell_h >= 16 && cell_w <= 4000 && cell_h <= 4000,
              "plot_montage: %d columns of %d × %d cells (need ≥ 1 and 16 .. 4000 pixels)", cols, cell_w, cell_h);
    return plot_guard(png_path, [&] { return draw_montage(png_path, title, images, captions, n, cols, cell_w, cell_h); });
}

extern "C" pcanbnn_status_t plot_png_stats(const char *png_path, int *width, int *height, double *variance)
{
    ARG_CHECK(png_path && width && height && variance, "plot_png_stats: NULL argument");
    return plot_guard(png_path, [&] {
        cv::Mat g;
        if (pcanbnn_status_t st = cvio_decode(png_path, 1, g)) return st;
        cv::Scalar mean, sd;
        cv::meanStdDev(g, mean, sd);
        *width = g.cols;
        *height = g.rows;
        *variance = sd[0] * sd[0];
        return PCANBNN_OK;
    });
}
