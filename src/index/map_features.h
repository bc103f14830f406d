/* map_features.h — how a map's method turns an image's part descriptors into the codes or vectors it stores
 * (internal; index/map_features.c). The frame query in search/ uses the same rules. */
#ifndef PCANBNN_INDEX_MAP_FEATURES_H
#define PCANBNN_INDEX_MAP_FEATURES_H

#include "index/map.h"

/* Check that `codec` fits map `m` for D-dimensional descriptors; *d_out = the vector dimension (real-valued
 * methods that project), else 0. The DCNN method needs no codec. */
pcanbnn_status_t mapf_check_codec(const pcanbnn_map_t *m, const pcanbnn_codec_t *codec, size_t D, unsigned *d_out);
/* Rows used for an image with `parts` parts (part 0 only, or up to MAP_MAX_PER_IMAGE parts). */
uint32_t mapf_rows_of(const pcanbnn_map_t *m, uint32_t parts);
/* Turn `total` descriptor rows (D floats each) into codes (binary maps) or d-dimensional vectors; `scratch` holds
 * total × the codec's PCA dims floats for projecting methods. */
pcanbnn_status_t mapf_prepare_rows(const pcanbnn_map_t *m, const pcanbnn_codec_t *codec, const float *rows, size_t total,
                                   size_t D, unsigned d, uint32_t *codes, float *vecs, float *scratch);

#endif
