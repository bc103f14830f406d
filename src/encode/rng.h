/* rng.h — the seeded random numbers of the binarisers (internal): xoshiro256** seeded by splitmix64, and
 * standard normals by Box–Muller. Same seed → same stream (no libc rand(), no global state): the integer stream
 * is identical everywhere, the normals up to libm's last-bit differences across platforms. */
#ifndef PCANBNN_ENC_RNG_H
#define PCANBNN_ENC_RNG_H

#include <math.h>
#include <stdint.h>

typedef struct enc_rng {
    uint64_t s[4];
    int has_spare;
    double spare;
} enc_rng_t;

static inline uint64_t enc_splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* `stream` separates independent uses of one user seed (e.g. the ITQ start and the SRP matrix). */
static inline void enc_rng_seed(enc_rng_t *r, uint64_t seed, uint64_t stream)
{
    uint64_t x = seed ^ (stream * 0xD1B54A32D192ED03ull);
    for (int i = 0; i < 4; i++) r->s[i] = enc_splitmix64(&x);
    r->has_spare = 0;
    r->spare = 0;
}

static inline uint64_t enc_rng_u64(enc_rng_t *r)
{
    uint64_t *s = r->s;
    uint64_t t = s[1] << 17, x = s[1] * 5;
    uint64_t res = ((x << 7) | (x >> 57)) * 9;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = (s[3] << 45) | (s[3] >> 19);
    return res;
}

/* Uniform in (0, 1): 53 random bits, never exactly 0. */
static inline double enc_rng_uniform(enc_rng_t *r) { return ((double)(enc_rng_u64(r) >> 11) + 0.5) * 0x1.0p-53; }

static inline double enc_rng_normal(enc_rng_t *r)
{
    if (r->has_spare) {
        r->has_spare = 0;
        return r->spare;
    }
    double u = enc_rng_uniform(r), v = enc_rng_uniform(r);
    double rad = sqrt(-2.0 * log(u)), th = 6.283185307179586476925 * v;
    r->spare = rad * sin(th);
    r->has_spare = 1;
    return rad * cos(th);
}

#endif
