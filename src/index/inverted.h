/* inverted.h — inverted-file construction and updates over CSR scoring codes (internal; see inverted.c). */
#ifndef PCANBNN_INDEX_INVERTED_H
#define PCANBNN_INDEX_INVERTED_H

#include <stdint.h>

#include "pcanbnn/core.h"

#define INV_DEAD UINT32_MAX

/* Add the scoring codes of images first .. last−1 (codes/off: CSR, off indexed by image) to the inverted file
 * *if_off_io / *if_post_io (both NULL for an empty file). On success both are replaced by new malloc'ed arrays and
 * the old ones are left for the caller to free (they may be mapped); on failure nothing changes. */
pcanbnn_status_t inv_append(uint32_t **if_off_io, uint32_t **if_post_io, unsigned bits, const uint32_t *codes,
                            const uint32_t *off, uint32_t first, uint32_t last);
/* Drop postings of removed images and renumber the rest: remap[j] is the new id of old image j or INV_DEAD.
 * Same replacement rule as inv_append. */
pcanbnn_status_t inv_remove(uint32_t **if_off_io, uint32_t **if_post_io, unsigned bits, const uint32_t *remap);

#endif
