/* classes.c — place classes from a library (docs/algorithms.md §3.2–3.3): Hamming-ball volumes, partial balls in the
 * specified tie-break order, and exact Hamming k-nearest library codes. */
#include <string.h>

#include "index/map.h"

uint64_t map_ball_volume(unsigned bits, unsigned r)
{
    uint64_t v = 0, c = 1; /* c = C(bits, k) */
    for (unsigned k = 0; k <= r && k <= bits; k++) {
        if (v > UINT64_MAX - c) return UINT64_MAX;
        v += c;
        /* C(b, k+1) = C(b, k) · (b − k) / (k + 1); exact in 64 bits for b ≤ 32 */
        c = c * (bits - k) / (k + 1);
    }
    return v;
}

void map_partial_ball(uint32_t *out, uint32_t g, unsigned bits, uint32_t n_p)
{
    /* full ball of the largest radius r with V(b, r) ≤ n_p, radius by radius, each shell in ascending mask order;
     * the last, partial shell is the start of shell r + 1 in that same order (the §3.3 tie-break). */
    uint32_t n = 0;
    for (unsigned rho = 0; rho <= bits && n < n_p; rho++) {
        if (rho == 0) {
            out[n++] = g;
            continue;
        }
        uint32_t limit = bits == 32 ? 0xFFFFFFFFu : ((1u << bits) - 1);
        uint32_t m = rho == 32 ? 0xFFFFFFFFu : ((1u << rho) - 1);
        for (;;) {
            out[n++] = g ^ m;
            if (n == n_p) return;
            if (rho == bits) break; /* the only mask of popcount b */
            /* the largest mask of popcount rho within `bits` is the top rho bits */
            uint32_t top = limit ^ (limit >> rho);
            if (m == top) break;
            m = map_next_mask(m);
        }
    }
}

void map_library_knn(uint32_t *out, uint32_t g, const uint32_t *lib, uint32_t n_lib, unsigned k, uint8_t *scratch)
{
    uint32_t hist[MAP_MAX_BITS + 2] = {0};
    for (uint32_t i = 0; i < n_lib; i++) {
        uint8_t d = (uint8_t)__builtin_popcount(g ^ lib[i]);
        scratch[i] = d;
        hist[d]++;
    }
    /* threshold distance t: #(d < t) < k ≤ #(d ≤ t); take every d < t and the first (k − #(d < t)) of d == t */
    uint32_t below = 0;
    unsigned t = 0;
    while (below + hist[t] < k) below += hist[t++];
    uint32_t n = 0, eq_left = k - below;
    for (uint32_t i = 0; i < n_lib && n < k; i++) {
        if (scratch[i] < t) {
            out[n++] = i;
        } else if (scratch[i] == t && eq_left) {
            out[n++] = i;
            eq_left--;
        }
    }
}
