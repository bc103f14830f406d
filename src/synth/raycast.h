/* raycast.h — ray casting in the 2.5-D world (internal). A ray is parametrised by its horizontal distance t:
 * p(t) = (ox + dx·t, oy + dy·t, oz + s·t) with (dx, dy) a unit vector and s the slope. With a level pinhole
 * camera every pixel of an image column shares (dx, dy), so rc_column walks the 2-D grid once per column and
 * collects the objects it crosses, sorted by entry distance; rc_pixel then resolves each pixel's slope against
 * that short list. rc_occluded answers "is anything in front of distance t_max" for the true-overlap test. */
#ifndef PCANBNN_SYNTH_RAYCAST_H
#define PCANBNN_SYNTH_RAYCAST_H

#include <stddef.h>
#include <stdint.h>

#include "synth/world.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RC_DYN 0x80000000u /* entry/hit object index refers to the per-frame dynamic list */
#define RC_GROUND (-1)
#define RC_SKY (-2)
enum { RC_FACE_TOP = 4, RC_FACE_BOTTOM = 5, RC_FACE_SIDE = 6 };

typedef struct rc_entry {
    float t_in, t_out;
    uint32_t obj;
    int face; /* entry face of the 2-D footprint (box edge 0..3, or RC_FACE_SIDE) */
} rc_entry_t;

typedef struct rc_hit {
    float t;     /* horizontal distance */
    int64_t obj; /* static index, RC_DYN | dynamic index, RC_GROUND or RC_SKY */
    int face;
} rc_hit_t;

typedef struct rc_scratch {
    uint32_t *stamp; /* per static object: last ray id that tested it */
    uint32_t ray;
    rc_entry_t *ent;
    float *smax;     /* smax[k] = max slope at which entries k.. can still be hit (upward rays) */
    size_t n, cap;
} rc_scratch_t;

pcanbnn_status_t rc_scratch_init(rc_scratch_t *s, const syn_world_t *w);
void rc_scratch_free(rc_scratch_t *s);

/* Collect the objects crossed by the column ray (static grid + the dyn list), for slopes in [s_lo, s_hi]. */
void rc_column(const syn_world_t *w, const syn_obj_t *dyn, size_t n_dyn, rc_scratch_t *s, float ox, float oy,
               float oz, float dx, float dy, float s_lo, float s_hi);
/* Nearest hit of slope s among the collected column entries, the ground or the sky. */
rc_hit_t rc_pixel(const syn_world_t *w, const syn_obj_t *dyn, const rc_scratch_t *s, float ox, float oy, float oz,
                  float dx, float dy, float sl);
/* 1 if a static object or the ground is hit at a horizontal distance < t_max − tol. */
int rc_occluded(const syn_world_t *w, rc_scratch_t *s, float ox, float oy, float oz, float dx, float dy, float sl,
                float t_max, float tol);

#ifdef __cplusplus
}
#endif

#endif
