/* rng.h — the library's one seeded random-number source (internal): splitmix64 (Steele, Lea & Flood 2014), its
 * output function as a stateless 64-bit mixer, and xoshiro256** seeded by it with Box–Muller standard normals.
 * No libc rand(), no global state: the same seed gives the same integer stream on every machine (the normals up
 * to libm's last-bit differences across platforms). Used by the binarisers, the evaluation protocol, VFC's control
 * points and the synthetic campus, each with its own seeding. */
#ifndef PCANBNN_CORE_RNG_H
#define PCANBNN_CORE_RNG_H

#include <math.h>
#include <stdint.h>

#define RNG_GOLDEN 0x9E3779B97F4A7C15ull /* splitmix64's increment, 2^64 / φ */

/* splitmix64's output function of z + RNG_GOLDEN: a bijective mixer, used as a hash (mix(x) is the number the
 * stream started at state x gives first). */
static inline uint64_t splitmix64_mix(uint64_t z)
{
    z += RNG_GOLDEN;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* The next number of the splitmix64 stream whose state is *state (advanced). */
static inline uint64_t splitmix64_next(uint64_t *state)
{
    uint64_t z = splitmix64_mix(*state);
    *state += RNG_GOLDEN;
    return z;
}

/* ---- xoshiro256** with standard normals ---- */

typedef struct rng_xoshiro {
    uint64_t s[4];
    int has_spare;
    double spare;
} rng_xoshiro_t;

/* `stream` separates independent uses of one user seed (e.g. the ITQ start and the SRP matrix). */
static inline void rng_xoshiro_seed(rng_xoshiro_t *r, uint64_t seed, uint64_t stream)
{
    uint64_t x = seed ^ (stream * 0xD1B54A32D192ED03ull);
    for (int i = 0; i < 4; i++) r->s[i] = splitmix64_next(&x);
    r->has_spare = 0;
    r->spare = 0;
}

static inline uint64_t rng_xoshiro_u64(rng_xoshiro_t *r)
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
static inline double rng_xoshiro_uniform(rng_xoshiro_t *r)
{
    return ((double)(rng_xoshiro_u64(r) >> 11) + 0.5) * 0x1.0p-53;
}

static inline double rng_xoshiro_normal(rng_xoshiro_t *r)
{
    if (r->has_spare) {
        r->has_spare = 0;
        return r->spare;
    }
    double u = rng_xoshiro_uniform(r), v = rng_xoshiro_uniform(r);
    double rad = sqrt(-2.0 * log(u)), th = 6.283185307179586476925 * v;
    r->spare = rad * sin(th);
    r->has_spare = 1;
    return rad * cos(th);
}

#endif
