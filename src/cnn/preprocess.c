/* preprocess.c — crop → warp → channel order → (x − mean) · scale → CHW floats (see cnn.h). */
#include <string.h>

#include "core/error.h"
#include "cnn/cnn.h"

void cnn_preprocess(const cnn_manifest_t *m, const uint8_t *bgr, float *out)
{
    cnn_preprocess_size(m, bgr, m->input_width, m->input_height, out);
}

void cnn_preprocess_size(const cnn_manifest_t *m, const uint8_t *bgr, int w, int h, float *out)
{
    const size_t plane = (size_t)w * h;
    /* source channel of output plane c: BGR input, so RGB networks read channel 2 - c */
    for (int c = 0; c < 3; c++) {
        const int src = m->rgb ? 2 - c : c;
        const float mean = m->mean[c], scale = m->scale[c];
        float *o = out + c * plane;
        for (size_t i = 0; i < plane; i++) o[i] = ((float)bgr[3 * i + src] - mean) * scale;
    }
}

pcanbnn_status_t cnn_crops(const cnn_manifest_t *m, const uint8_t *bgr, int width, int height, size_t stride,
                           const int32_t *boxes, size_t n, float *out, uint8_t *scratch)
{
    ARG_CHECK(m && bgr && boxes && out && scratch, "cnn_crops: NULL argument");
    const size_t in_sz = (size_t)3 * m->input_width * m->input_height;
    for (size_t i = 0; i < n; i++) {
        pcanbnn_status_t st = cv_crop_warp(bgr, width, height, stride, boxes + 4 * i, m->input_width,
                                           m->input_height, scratch);
        if (st) return err_prefix(st, "part %zu", i);
        cnn_preprocess(m, scratch, out + i * in_sz);
    }
    return PCANBNN_OK;
}
