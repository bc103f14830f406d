/* roi.c — shared-trunk part features (the "roi" part mode, see cnn.h): one trunk forward per frame, each part's
 * dense rows pooled from the trunk's feature map over the part's box (ROI-align). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cnn/cnn.h"
#include "core/error.h"

void cnn_roi_input_size(const pcanbnn_model_t *m, int img_w, int img_h, int *rw, int *rh)
{
    const int side = m->roi_side > 0 ? m->roi_side : CNN_ROI_DEFAULT_SIDE;
    const int lw = img_w >= img_h;
    const double s = (double)side / (double)(lw ? img_w : img_h);
    /* the other side at the same scale, both rounded to the network's stride (no partial cells at the border) */
    const double other = (lw ? img_h : img_w) * s;
    int o = (int)lround(other / CNN_ROI_ALIGN) * CNN_ROI_ALIGN;
    if (o < CNN_ROI_ALIGN) o = CNN_ROI_ALIGN;
    int l = (side + CNN_ROI_ALIGN / 2) / CNN_ROI_ALIGN * CNN_ROI_ALIGN;
    if (l < CNN_ROI_ALIGN) l = CNN_ROI_ALIGN;
    *rw = lw ? l : o;
    *rh = lw ? o : l;
}

pcanbnn_status_t cnn_roi_probe(pcanbnn_model_t *m)
{
    const cnn_manifest_t *man = &m->man;
    m->roi_refusal[0] = '\0';
    int dims[CVDNN_MAX_DIMS], nd = 0;
    pcanbnn_status_t st =
        cvdnn_layer_shape(m->net, man->trunk_layer, 1, 3, man->input_height, man->input_width, dims, &nd);
    if (st) return st;
    if (nd != 4) {
        snprintf(m->roi_refusal, sizeof m->roi_refusal,
                 "%s: trunk_layer '%s' gives a %d-D output; roi part features pool a 4-D feature map (N × C × H × W)",
                 man->path, man->trunk_layer, nd);
        return PCANBNN_OK;
    }
    m->map_c = dims[1];
    m->grid_h = dims[2];
    m->grid_w = dims[3];
    if ((size_t)m->grid_h * m->grid_w * (man->dense_kind == CNN_DENSE_FC ? (size_t)m->map_c : 1) !=
        m->rows * (man->dense_kind == CNN_DENSE_FC ? m->K : 1)) {
        snprintf(m->roi_refusal, sizeof m->roi_refusal, "%s: trunk_layer '%s': %d×%d×%d does not match the dense rows",
                 man->path, man->trunk_layer, dims[1], dims[2], dims[3]);
        return PCANBNN_OK;
    }
    /* the trunk must be fully convolutional up to trunk_layer: at twice the input size the map grows */
    int d2[CVDNN_MAX_DIMS], n2 = 0;
    st = cvdnn_layer_shape(m->net, man->trunk_layer, 1, 3, 2 * man->input_height, 2 * man->input_width, d2, &n2);
    if (st) {
        snprintf(m->roi_refusal, sizeof m->roi_refusal,
                 "%s: trunk_layer '%s' cannot be computed on a %d×%d frame (%s)", man->path, man->trunk_layer,
                 2 * man->input_width, 2 * man->input_height, pcanbnn_last_error());
        pcanbnn_clear_error();
        return PCANBNN_OK;
    }
    if (n2 != 4 || d2[1] != dims[1] || d2[2] <= dims[2] || d2[3] <= dims[3]) {
        snprintf(m->roi_refusal, sizeof m->roi_refusal,
                 "%s: trunk_layer '%s' does not keep a spatial map on a larger frame (%d dims, %d×%d at %d×%d input)",
                 man->path, man->trunk_layer, n2, n2 >= 4 ? d2[3] : 0, n2 >= 4 ? d2[2] : 0, 2 * man->input_width,
                 2 * man->input_height);
        return PCANBNN_OK;
    }
    /* OpenCV's forward sizes every layer of the network, also those after trunk_layer (e.g. a Reshape to a
     * fixed size before the fc layers): all of them must accept the larger frame */
    char bad[CNN_LAYER_MAX], type[64];
    if ((st = cvdnn_first_bad_layer(m->net, 1, 3, 2 * man->input_height, 2 * man->input_width, bad, sizeof bad, type,
                                    sizeof type)))
        return st;
    if (bad[0])
        snprintf(m->roi_refusal, sizeof m->roi_refusal,
                 "%s: layer '%s' (%s) does not accept a frame larger than the %d×%d input (OpenCV sizes every layer, "
                 "also those after trunk_layer '%s')",
                 man->path, bad, type, man->input_width, man->input_height, man->trunk_layer);
    return PCANBNN_OK;
}

/* Bilinear sample of the HWC map at map coordinates (x, y), clamped to the map, added to acc (C floats) × w. */
static void sample_add(const float *hwc, int C, int Hf, int Wf, float x, float y, float w, float *acc)
{
    if (x < 0) x = 0;
    if (y < 0) y = 0;
    if (x > (float)(Wf - 1)) x = (float)(Wf - 1);
    if (y > (float)(Hf - 1)) y = (float)(Hf - 1);
    const int x0 = (int)x, y0 = (int)y;
    const int x1 = x0 + 1 < Wf ? x0 + 1 : x0, y1 = y0 + 1 < Hf ? y0 + 1 : y0;
    const float ax = x - (float)x0, ay = y - (float)y0;
    const float w00 = w * (1 - ax) * (1 - ay), w01 = w * ax * (1 - ay), w10 = w * (1 - ax) * ay, w11 = w * ax * ay;
    const float *p00 = hwc + ((size_t)y0 * Wf + x0) * C, *p01 = hwc + ((size_t)y0 * Wf + x1) * C;
    const float *p10 = hwc + ((size_t)y1 * Wf + x0) * C, *p11 = hwc + ((size_t)y1 * Wf + x1) * C;
    for (int c = 0; c < C; c++) acc[c] += w00 * p00[c] + w01 * p01[c] + w10 * p10[c] + w11 * p11[c];
}

void cnn_roi_align(const float *hwc, int C, int Hf, int Wf, int img_w, int img_h, const int32_t box[4], int gh,
                   int gw, int chw_out, float *out, float *tmp)
{
    /* image pixel u ↦ map coordinate u · Wf / img_w − ½ (cell j's centre is at map coordinate j) */
    const float sx = (float)Wf / (float)img_w, sy = (float)Hf / (float)img_h;
    const float bx = (float)box[0] * sx - 0.5f, by = (float)box[1] * sy - 0.5f;
    const float bin_w = (float)box[2] * sx / (float)gw, bin_h = (float)box[3] * sy / (float)gh;
    /* samples per bin and axis: enough that no cell inside a bin is skipped (one at the centre for bins ≤ 1 cell) */
    const int nsx = bin_w > 1 ? (int)ceilf(bin_w - 1e-4f) : 1, nsy = bin_h > 1 ? (int)ceilf(bin_h - 1e-4f) : 1;
    const float wgt = 1.0f / (float)(nsx * nsy);
    for (int i = 0; i < gh; i++)
        for (int j = 0; j < gw; j++) {
            float *acc = chw_out ? tmp : out + ((size_t)i * gw + j) * C;
            memset(acc, 0, (size_t)C * sizeof *acc);
            for (int a = 0; a < nsy; a++) {
                const float y = by + ((float)i + ((float)a + 0.5f) / (float)nsy) * bin_h;
                for (int b = 0; b < nsx; b++) {
                    const float x = bx + ((float)j + ((float)b + 0.5f) / (float)nsx) * bin_w;
                    sample_add(hwc, C, Hf, Wf, x, y, wgt, acc);
                }
            }
            if (chw_out)
                for (int c = 0; c < C; c++) out[((size_t)c * gh + i) * gw + j] = acc[c];
        }
}

pcanbnn_status_t cnn_frame_input(const cnn_manifest_t *man, const uint8_t *bgr, int width, int height, size_t stride,
                                 int rw, int rh, float *out, uint8_t *scratch)
{
    const int32_t whole[4] = {0, 0, width, height};
    pcanbnn_status_t st = cv_crop_warp(bgr, width, height, stride, whole, rw, rh, scratch);
    if (st) return err_prefix(st, "frame");
    cnn_preprocess_size(man, scratch, rw, rh, out);
    return PCANBNN_OK;
}

pcanbnn_status_t cnn_trunk_maps(pcanbnn_model_t *model, const float *input, size_t n, int rw, int rh, float **maps,
                                int *hf, int *wf)
{
    ARG_CHECK(model && input && maps && hf && wf && n >= 1, "cnn_trunk_maps: bad argument");
    *maps = NULL;
    const char *layer = model->man.trunk_layer;
    cvdnn_blob_t out;
    pthread_mutex_lock(&model->lock);
    pcanbnn_status_t st = cvdnn_forward(model->net, input, (int)n, 3, rh, rw, &layer, 1, &out);
    pthread_mutex_unlock(&model->lock);
    if (st) return st;
    if (out.ndims != 4 || out.dims[1] != model->map_c) {
        st = err_set(PCANBNN_ERR_BACKEND, "%s: trunk_layer '%s' gave a %d-D output with %d channels on a %d×%d frame",
                     model->man.path, layer, out.ndims, out.ndims >= 2 ? out.dims[1] : 0, rw, rh);
        cvdnn_blob_free(&out);
        return st;
    }
    const int C = out.dims[1], H = out.dims[2], W = out.dims[3];
    const size_t per = (size_t)C * H * W;
    float *hwc = malloc(n * per * sizeof *hwc);
    if (!hwc) {
        cvdnn_blob_free(&out);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "cnn_trunk_maps: %zu maps", n);
    }
    for (size_t b = 0; b < n; b++) {
        const float *s = out.data + b * per;
        float *d = hwc + b * per;
        for (int c = 0; c < C; c++)
            for (int p = 0; p < H * W; p++) d[(size_t)p * C + c] = s[(size_t)c * H * W + p];
    }
    cvdnn_blob_free(&out);
    *maps = hwc;
    *hf = H;
    *wf = W;
    return PCANBNN_OK;
}

pcanbnn_status_t cnn_roi_rows(const pcanbnn_model_t *model, const float *hwc, int hf, int wf, int img_w, int img_h,
                              const int32_t *boxes, size_t n, float *rows)
{
    const int C = model->map_c, fc = model->man.dense_kind == CNN_DENSE_FC;
    const size_t per = model->rows * model->K;
    float *tmp = fc ? malloc((size_t)C * sizeof *tmp) : NULL;
    if (fc && !tmp) return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "roi pooling");
    for (size_t i = 0; i < n; i++) {
        const int32_t *b = boxes + 4 * i;
        /* clip to the frame, as the crops are */
        int32_t x0 = b[0] < 0 ? 0 : b[0], y0 = b[1] < 0 ? 0 : b[1];
        int64_t x1 = (int64_t)b[0] + b[2], y1 = (int64_t)b[1] + b[3];
        if (x1 > img_w) x1 = img_w;
        if (y1 > img_h) y1 = img_h;
        if (x1 <= x0 || y1 <= y0) {
            free(tmp);
            return err_set(PCANBNN_ERR_INVALID_ARGUMENT, "part %zu: box (%d, %d, %d, %d) is empty inside the %d×%d image",
                           i, b[0], b[1], b[2], b[3], img_w, img_h);
        }
        const int32_t clipped[4] = {x0, y0, (int32_t)(x1 - x0), (int32_t)(y1 - y0)};
        cnn_roi_align(hwc, C, hf, wf, img_w, img_h, clipped, model->grid_h, model->grid_w, fc, rows + i * per, tmp);
    }
    free(tmp);
    return PCANBNN_OK;
}
