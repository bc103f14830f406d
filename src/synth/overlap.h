/* overlap.h — the true view overlap of the synthetic world (internal): the fraction of view a's sample pixels
 * that show a static surface whose point b sees (inside b's image, not occluded). */
#ifndef PCANBNN_SYNTH_OVERLAP_H
#define PCANBNN_SYNTH_OVERLAP_H

#include <stddef.h>

#include "synth/raycast.h"
#include "synth/world.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Surface points of view a on the world's overlap grid (ov_width × ov_height, same FOV): pts receives
 * *n ≤ ov_width·ov_height points (x, y, z) of the non-sky samples. pts holds 3·ov_width·ov_height floats. */
void overlap_points(const syn_world_t *w, rc_scratch_t *sc, const syn_pose_t *a, float *pts, size_t *n);
/* How many of the n points view b sees (frustum of the overlap grid + depth test by a ray from b). */
size_t overlap_visible(const syn_world_t *w, rc_scratch_t *sc, const syn_pose_t *b, const float *pts, size_t n);

#ifdef __cplusplus
}
#endif

#endif
