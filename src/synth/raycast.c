/* raycast.c — 2-D grid traversal (Amanatides & Woo) and ray–object tests for boxes, vertical cylinders and
 * ellipsoids in the horizontal-distance parametrisation of raycast.h. */
#include "synth/raycast.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"

#define T_FAR 1e30f

pcanbnn_status_t rc_scratch_init(rc_scratch_t *s, const syn_world_t *w)
{
    memset(s, 0, sizeof *s);
    s->stamp = calloc(w->n_obj + 1, sizeof *s->stamp);
    s->cap = 256;
    s->ent = malloc(s->cap * sizeof *s->ent);
    s->smax = malloc(s->cap * sizeof *s->smax);
    if (!s->stamp || !s->ent || !s->smax) {
        rc_scratch_free(s);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "synth: out of memory (ray scratch)");
    }
    return PCANBNN_OK;
}

void rc_scratch_free(rc_scratch_t *s)
{
    free(s->stamp);
    free(s->ent);
    free(s->smax);
    memset(s, 0, sizeof *s);
}

/* 2-D footprint: entry/exit distances along (dx, dy) from (ox, oy). */
static int footprint(const syn_obj_t *b, float ox, float oy, float dx, float dy, float *t_in, float *t_out,
                     int *face)
{
    if (b->kind == OBJ_BOX) {
        float tin = -T_FAR, tout = T_FAR;
        int f = 0;
        for (int e = 0; e < 4; e++) {
            float den = b->nx[e] * dx + b->ny[e] * dy;
            float num = b->d[e] - (b->nx[e] * ox + b->ny[e] * oy);
            if (fabsf(den) < 1e-12f) {
                if (num < 0) return 0;
                continue;
            }
            float t = num / den;
            if (den < 0) {
                if (t > tin) tin = t, f = e;
            } else if (t < tout) {
                tout = t;
            }
        }
        if (tin > tout || tout < 0) return 0;
        *t_in = tin, *t_out = tout, *face = f;
        return 1;
    }
    /* circle: solved around the closest approach t_m (stable for thin poles far away) */
    float px = ox - b->cx, py = oy - b->cy;
    float tm = -(px * dx + py * dy);
    float mx = px + dx * tm, my = py + dy * tm;
    float disc = b->r * b->r - (mx * mx + my * my);
    if (disc <= 0) return 0;
    float sq = sqrtf(disc);
    float t1 = tm + sq;
    if (t1 < 0) return 0;
    *t_in = tm - sq, *t_out = t1, *face = RC_FACE_SIDE;
    return 1;
}

/* 3-D hit of slope sl within an entry's footprint interval; returns the hit distance or T_FAR. */
static float hit3d(const syn_obj_t *b, const rc_entry_t *e, float ox, float oy, float oz, float dx, float dy,
                   float sl, int *face)
{
    if (b->kind == OBJ_ELL) {
        /* a·t² + 2·bb·t + c = 0, solved around the point of closest approach t_mid = −bb/a, where the quadratic
         * form is evaluated on small numbers (stable near the silhouette, far from the origin) */
        float ir2 = 1.0f / (b->r * b->r), irz2 = 1.0f / (b->rz * b->rz);
        float px = ox - b->cx, py = oy - b->cy, pz = oz - b->cz;
        float a = ir2 + sl * sl * irz2;
        float bb = (px * dx + py * dy) * ir2 + sl * pz * irz2;
        float tm = -bb / a;
        float mx = px + dx * tm, my = py + dy * tm, mz = pz + sl * tm;
        float cm = (mx * mx + my * my) * ir2 + mz * mz * irz2 - 1.0f;
        if (cm >= 0) return T_FAR;
        float tau = sqrtf(-cm / a);
        float t = tm - tau;
        if (t < 0) return T_FAR; /* origin inside or the ellipsoid behind: never for cameras */
        *face = RC_FACE_SIDE;
        return t;
    }
    float tin = e->t_in;
    if (tin < 0) tin = 0;
    float z = oz + sl * tin;
    if (z >= b->z0 && z <= b->z1) {
        if (e->t_in < 0) return T_FAR; /* origin inside the solid */
        *face = e->face;
        return tin;
    }
    if (z > b->z1 && sl < 0) {
        float t = (b->z1 - oz) / sl;
        if (t <= e->t_out) {
            *face = RC_FACE_TOP;
            return t;
        }
    } else if (z < b->z0 && sl > 0) {
        float t = (b->z0 - oz) / sl;
        if (t <= e->t_out) {
            *face = RC_FACE_BOTTOM;
            return t;
        }
    }
    return T_FAR;
}

/* Grid walk state. */
typedef struct dda {
    int ix, iy, sx, sy;
    float tmx, tmy, tdx, tdy, t; /* t: entry distance of the current cell */
} dda_t;

static int dda_init(dda_t *g, const syn_world_t *w, float ox, float oy, float dx, float dy)
{
    float fx = (ox - w->g0) / w->cell, fy = (oy - w->g0) / w->cell;
    g->ix = (int)floorf(fx), g->iy = (int)floorf(fy);
    if (g->ix < 0 || g->iy < 0 || g->ix >= w->gw || g->iy >= w->gw) return 0;
    g->sx = dx > 0 ? 1 : -1, g->sy = dy > 0 ? 1 : -1;
    float adx = fabsf(dx), ady = fabsf(dy);
    g->tdx = adx > 1e-9f ? w->cell / adx : T_FAR;
    g->tdy = ady > 1e-9f ? w->cell / ady : T_FAR;
    float bx = w->g0 + (g->ix + (dx > 0)) * w->cell, by = w->g0 + (g->iy + (dy > 0)) * w->cell;
    g->tmx = adx > 1e-9f ? (bx - ox) / dx : T_FAR;
    g->tmy = ady > 1e-9f ? (by - oy) / dy : T_FAR;
    g->t = 0;
    return 1;
}

static int dda_step(dda_t *g, const syn_world_t *w)
{
    if (g->tmx < g->tmy) {
        g->t = g->tmx;
        g->tmx += g->tdx;
        g->ix += g->sx;
    } else {
        g->t = g->tmy;
        g->tmy += g->tdy;
        g->iy += g->sy;
    }
    return g->ix >= 0 && g->iy >= 0 && g->ix < w->gw && g->iy < w->gw;
}

static void push_entry(rc_scratch_t *s, float tin, float tout, uint32_t obj, int face)
{
    if (s->n == s->cap) {
        size_t cap = 2 * s->cap;
        rc_entry_t *e = realloc(s->ent, cap * sizeof *e);
        float *m = realloc(s->smax, cap * sizeof *m);
        if (e) s->ent = e;
        if (m) s->smax = m;
        if (!e || !m) return; /* drop the entry: rendering degrades, never crashes */
        s->cap = cap;
    }
    s->ent[s->n++] = (rc_entry_t){tin, tout, obj, face};
}

void rc_column(const syn_world_t *w, const syn_obj_t *dyn, size_t n_dyn, rc_scratch_t *s, float ox, float oy,
               float oz, float dx, float dy, float s_lo, float s_hi)
{
    s->n = 0;
    if (++s->ray == 0) {
        memset(s->stamp, 0, (w->n_obj + 1) * sizeof *s->stamp);
        s->ray = 1;
    }
    float block = T_FAR; /* nearest entry of an object that covers every slope of the column */
    dda_t g;
    if (dda_init(&g, w, ox, oy, dx, dy)) {
        do {
            if (g.t > block) break;
            size_t c = (size_t)g.iy * w->gw + g.ix;
            for (uint32_t k = w->cell_off[c]; k < w->cell_off[c + 1]; k++) {
                uint32_t i = w->cell_obj[k];
                if (s->stamp[i] == s->ray) continue;
                s->stamp[i] = s->ray;
                const syn_obj_t *b = &w->obj[i];
                float tin, tout;
                int face;
                if (!footprint(b, ox, oy, dx, dy, &tin, &tout, &face)) continue;
                push_entry(s, tin, tout, i, face);
                if (b->kind != OBJ_ELL && tin > 0 && b->z0 <= oz + s_lo * tin && b->z1 >= oz + s_hi * tin &&
                    tin < block)
                    block = tin;
            }
        } while (dda_step(&g, w));
    }
    for (size_t i = 0; i < n_dyn; i++) {
        float tin, tout;
        int face;
        if (footprint(&dyn[i], ox, oy, dx, dy, &tin, &tout, &face) && tin < block)
            push_entry(s, tin, tout, RC_DYN | (uint32_t)i, face);
    }
    /* sort by entry distance (insertion sort: short lists, stable, deterministic) */
    rc_entry_t *e = s->ent;
    for (size_t i = 1; i < s->n; i++) {
        rc_entry_t x = e[i];
        size_t j = i;
        while (j > 0 && e[j - 1].t_in > x.t_in) {
            e[j] = e[j - 1];
            j--;
        }
        e[j] = x;
    }
    float m = -T_FAR;
    for (size_t k = s->n; k-- > 0;) {
        const syn_obj_t *b = (e[k].obj & RC_DYN) ? &dyn[e[k].obj & ~RC_DYN] : &w->obj[e[k].obj];
        float v = e[k].t_in > 1e-3f ? (b->z1 - oz) / e[k].t_in : T_FAR;
        if (v > m) m = v;
        s->smax[k] = m;
    }
}

rc_hit_t rc_pixel(const syn_world_t *w, const syn_obj_t *dyn, const rc_scratch_t *s, float ox, float oy, float oz,
                  float dx, float dy, float sl)
{
    rc_hit_t h = {T_FAR, RC_SKY, 0};
    if (sl < 0) h.t = oz / -sl, h.obj = RC_GROUND;
    for (size_t k = 0; k < s->n; k++) {
        const rc_entry_t *e = &s->ent[k];
        if (e->t_in >= h.t) break;
        if (sl > 0 && sl > s->smax[k]) break;
        const syn_obj_t *b = (e->obj & RC_DYN) ? &dyn[e->obj & ~RC_DYN] : &w->obj[e->obj];
        int face = 0;
        float t = hit3d(b, e, ox, oy, oz, dx, dy, sl, &face);
        if (t < h.t) {
            h.t = t;
            h.obj = (e->obj & RC_DYN) ? (int64_t)e->obj : (int64_t)e->obj;
            h.face = face;
        }
    }
    return h;
}

int rc_occluded(const syn_world_t *w, rc_scratch_t *s, float ox, float oy, float oz, float dx, float dy, float sl,
                float t_max, float tol)
{
    float limit = t_max - tol;
    if (sl < 0 && oz / -sl < limit) return 1;
    if (++s->ray == 0) {
        memset(s->stamp, 0, (w->n_obj + 1) * sizeof *s->stamp);
        s->ray = 1;
    }
    dda_t g;
    if (!dda_init(&g, w, ox, oy, dx, dy)) return 0;
    do {
        if (g.t >= limit) return 0;
        size_t c = (size_t)g.iy * w->gw + g.ix;
        for (uint32_t k = w->cell_off[c]; k < w->cell_off[c + 1]; k++) {
            uint32_t i = w->cell_obj[k];
            if (s->stamp[i] == s->ray) continue;
            s->stamp[i] = s->ray;
            const syn_obj_t *b = &w->obj[i];
            rc_entry_t e;
            if (!footprint(b, ox, oy, dx, dy, &e.t_in, &e.t_out, &e.face)) continue;
            if (e.t_in >= limit) continue;
            int face;
            float t = hit3d(b, &e, ox, oy, oz, dx, dy, sl, &face);
            if (t < limit) return 1;
        }
    } while (dda_step(&g, w));
    return 0;
}
