/* overlap.c — true view overlap by depth-tested reprojection. View a's sample rays give surface points; each
 * point is projected into b's pinhole camera and, when it falls inside b's image, a ray from b's centre to the
 * point decides visibility: nothing static may be hit before it (tolerance 2 cm + 0.2 % of the distance, so a
 * point is not occluded by its own surface). This is the exact analogue of comparing against b's depth buffer,
 * without its quantisation at grazing angles. Moving people and vehicles are left out (they are not the place). */
#include "synth/overlap.h"

#include <math.h>

#include "synth/render.h"

void overlap_points(const syn_world_t *w, rc_scratch_t *sc, const syn_pose_t *a, float *pts, size_t *n)
{
    int W = w->p.ov_width, H = w->p.ov_height;
    double f = world_focal(w, W);
    float ox = (float)a->x, oy = (float)a->y, oz = (float)w->p.cam_z;
    float s_half = (float)(0.5 * H / f);
    size_t k = 0;
    for (int i = 0; i < W; i++) {
        float dx, dy, il;
        render_column_dir(a->heading_deg, i, W, f, &dx, &dy, &il);
        rc_column(w, NULL, 0, sc, ox, oy, oz, dx, dy, -s_half * il * 1.01f, s_half * il * 1.01f);
        for (int j = 0; j < H; j++) {
            float sl = -(float)((j + 0.5 - 0.5 * H) / f) * il;
            rc_hit_t h = rc_pixel(w, NULL, sc, ox, oy, oz, dx, dy, sl);
            if (h.obj == RC_SKY) continue;
            pts[3 * k] = ox + dx * h.t;
            pts[3 * k + 1] = oy + dy * h.t;
            pts[3 * k + 2] = oz + sl * h.t;
            k++;
        }
    }
    *n = k;
}

size_t overlap_visible(const syn_world_t *w, rc_scratch_t *sc, const syn_pose_t *b, const float *pts, size_t n)
{
    int W = w->p.ov_width, H = w->p.ov_height;
    double f = world_focal(w, W);
    double hr = b->heading_deg * (3.14159265358979323846 / 180.0);
    float fx = (float)cos(hr), fy = (float)sin(hr), rx = fy, ry = -fx;
    float ox = (float)b->x, oy = (float)b->y, oz = (float)w->p.cam_z;
    size_t seen = 0;
    for (size_t k = 0; k < n; k++) {
        float qx = pts[3 * k] - ox, qy = pts[3 * k + 1] - oy, qz = pts[3 * k + 2] - oz;
        float fwd = qx * fx + qy * fy;
        if (fwd <= 1e-3f) continue;
        float u = (float)(f * (qx * rx + qy * ry) / fwd + 0.5 * W);
        float v = (float)(-f * qz / fwd + 0.5 * H);
        if (u < 0 || u >= W || v < 0 || v >= H) continue;
        float hd = sqrtf(qx * qx + qy * qy);
        if (hd < 1e-3f) continue;
        float tol = 0.02f + 0.002f * hd;
        if (!rc_occluded(w, sc, ox, oy, oz, qx / hd, qy / hd, qz / hd, hd, tol)) seen++;
    }
    return seen;
}
