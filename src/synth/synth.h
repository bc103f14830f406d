/* synth.h — internal pieces of the synthetic data-set driver, reachable by the benchmark. */
#ifndef PCANBNN_SYNTH_SYNTH_H
#define PCANBNN_SYNTH_SYNTH_H

#include "synth/world.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Compute the true-overlap table of every view of w against its nearest viewpoints on the other paths and write
 * it to dir/overlap.csv. threads ≥ 1; progress may be NULL. */
pcanbnn_status_t synth_write_overlap(const syn_world_t *w, const char *dir, int threads, pcanbnn_progress_fn progress,
                                     void *user);

#ifdef __cplusplus
}
#endif

#endif
