/* inverted.c — the inverted file over scoring codes (docs/algorithms.md §3.4): if_off[2^b + 1] and if_post[] hold, for
 * every code value, the ascending ids of the images whose scoring codes contain it (once per image). Built from
 * scratch, extended by appended images, and filtered by removals, each in one pass over the offsets: the result of
 * every update is identical to a fresh build. */
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "index/inverted.h"

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

/* Sorted unique copy of codes[0..n) into tmp (n ≤ tmp capacity); returns the unique count. */
static uint32_t unique_codes(uint32_t *tmp, const uint32_t *codes, uint32_t n)
{
    memcpy(tmp, codes, n * sizeof *tmp);
    qsort(tmp, n, sizeof *tmp, cmp_u32);
    uint32_t u = 0;
    for (uint32_t i = 0; i < n; i++)
        if (u == 0 || tmp[u - 1] != tmp[i]) tmp[u++] = tmp[i];
    return u;
}

static uint32_t max_run(const uint32_t *off, uint32_t lo, uint32_t hi)
{
    uint32_t m = 0;
    for (uint32_t j = lo; j < hi; j++)
        if (off[j + 1] - off[j] > m) m = off[j + 1] - off[j];
    return m;
}

pcanbnn_status_t inv_append(uint32_t **if_off_io, uint32_t **if_post_io, unsigned bits, const uint32_t *codes,
                            const uint32_t *off, uint32_t first, uint32_t last)
{
    size_t n_values = (size_t)1 << bits;
    const uint32_t *old_off = *if_off_io, *old_post = *if_post_io;
    uint64_t old_total = old_off ? old_off[n_values] : 0;
    uint32_t *cnt = calloc(n_values + 1, sizeof *cnt);
    uint32_t *tmp = malloc((size_t)(max_run(off, first, last) + 1) * sizeof *tmp);
    if (!cnt || !tmp) {
        free(cnt);
        free(tmp);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "inverted file: out of memory for %zu code values", n_values);
    }
    uint64_t added = 0;
    for (uint32_t j = first; j < last; j++) {
        uint32_t u = unique_codes(tmp, codes + off[j], off[j + 1] - off[j]);
        for (uint32_t i = 0; i < u; i++) cnt[tmp[i]]++;
        added += u;
    }
    if (old_total + added > UINT32_MAX) {
        free(cnt);
        free(tmp);
        return err_set(PCANBNN_ERR_UNSUPPORTED, "inverted file: more than 2^32 postings");
    }
    uint32_t *new_off = malloc((n_values + 1) * sizeof *new_off);
    uint32_t *new_post = malloc((size_t)(old_total + added + 1) * sizeof *new_post);
    if (!new_off || !new_post) {
        free(cnt);
        free(tmp);
        free(new_off);
        free(new_post);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "inverted file: out of memory for %llu postings",
                       (unsigned long long)(old_total + added));
    }
    /* offsets and old postings; cnt becomes the write cursor of the new postings of each value */
    uint32_t pos = 0;
    for (size_t c = 0; c < n_values; c++) {
        new_off[c] = pos;
        uint32_t n_old = old_off ? old_off[c + 1] - old_off[c] : 0;
        if (n_old) memcpy(new_post + pos, old_post + old_off[c], n_old * sizeof *new_post);
        uint32_t n_new = cnt[c];
        cnt[c] = pos + n_old;
        pos += n_old + n_new;
    }
    new_off[n_values] = pos;
    /* appended images have the largest ids, so each list stays ascending */
    for (uint32_t j = first; j < last; j++) {
        uint32_t u = unique_codes(tmp, codes + off[j], off[j + 1] - off[j]);
        for (uint32_t i = 0; i < u; i++) new_post[cnt[tmp[i]]++] = j;
    }
    free(cnt);
    free(tmp);
    *if_off_io = new_off;
    *if_post_io = new_post;
    return PCANBNN_OK;
}

pcanbnn_status_t inv_remove(uint32_t **if_off_io, uint32_t **if_post_io, unsigned bits, const uint32_t *remap)
{
    size_t n_values = (size_t)1 << bits;
    const uint32_t *old_off = *if_off_io, *old_post = *if_post_io;
    uint32_t *new_off = malloc((n_values + 1) * sizeof *new_off);
    uint32_t *new_post = malloc(((size_t)old_off[n_values] + 1) * sizeof *new_post);
    if (!new_off || !new_post) {
        free(new_off);
        free(new_post);
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "inverted file: out of memory");
    }
    uint32_t pos = 0;
    for (size_t c = 0; c < n_values; c++) {
        new_off[c] = pos;
        for (uint32_t p = old_off[c]; p < old_off[c + 1]; p++) {
            uint32_t j = remap[old_post[p]];
            if (j != INV_DEAD) new_post[pos++] = j;
        }
    }
    new_off[n_values] = pos;
    *if_off_io = new_off;
    *if_post_io = new_post;
    return PCANBNN_OK;
}
