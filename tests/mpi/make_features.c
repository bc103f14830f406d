#define _POSIX_C_SOURCE 200809L
/* make_features.c — a random feature file for the MPI tests (no model needed): make_features OUT N_IMAGES DIM SEED.
 * Each image has 1 + (i mod 7) parts; descriptors are clusters around a few centres, so codes repeat (ties). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "features/featset.h"

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: make_features OUT N_IMAGES DIM SEED\n");
        return 2;
    }
    uint32_t n = (uint32_t)atoi(argv[2]), dim = (uint32_t)atoi(argv[3]);
    unsigned long long s = strtoull(argv[4], NULL, 10) * 2654435761ull + 1;
    uint32_t total = 0;
    for (uint32_t i = 0; i < n; i++) total += 1 + i % 7;
    feat_set_t fs;
    if (featset_alloc(&fs, n, total, dim)) return 1;
    fs.off[0] = 0;
    for (uint32_t i = 0; i < n; i++) fs.off[i + 1] = fs.off[i] + 1 + i % 7;
    float centre[8][256];
    for (int c = 0; c < 8; c++)
        for (uint32_t t = 0; t < dim && t < 256; t++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            centre[c][t] = (float)((s >> 40) % 1000) / 500.0f - 1.0f;
        }
    for (uint32_t p = 0; p < total; p++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        int c = (int)((s >> 33) % 8);
        for (uint32_t t = 0; t < dim; t++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            fs.desc[(size_t)p * dim + t] = centre[c][t % 256] + (float)((s >> 40) % 100) / 400.0f;
        }
        fs.boxes[4 * p + 2] = fs.boxes[4 * p + 3] = 10;
    }
    fs.names = calloc(n, sizeof *fs.names);
    for (uint32_t i = 0; i < n; i++) {
        fs.names[i] = malloc(32);
        snprintf(fs.names[i], 32, "img/%04u.png", i);
    }
    fs.model = strdup("random");
    fs.proposer = strdup("random");
    pcanbnn_status_t st = featfile_write(argv[1], &fs);
    if (st) fprintf(stderr, "make_features: %s\n", pcanbnn_last_error());
    featset_free(&fs);
    return st ? 1 : 0;
}
