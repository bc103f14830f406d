/* noise.h — deterministic hashing, value noise and filtered periodic patterns for the procedural textures
 * (internal, header-only so the shading loops inline them). Everything is a pure function of its arguments,
 * so renders are byte-identical for any thread count. Filtering: each pattern takes the pixel footprint `fp`
 * (metres covered by one pixel at the hit point) and returns the box-filtered value, which keeps distant
 * façades from aliasing into noise that would differ between neighbouring viewpoints. */
#ifndef PCANBNN_SYNTH_NOISE_H
#define PCANBNN_SYNTH_NOISE_H

#include <math.h>
#include <stdint.h>

static inline float nz_max(float a, float b) { return a > b ? a : b; }
static inline float nz_min(float a, float b) { return a < b ? a : b; }

static inline uint32_t nz_hash(uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

static inline uint32_t nz_hash3(uint32_t a, uint32_t b, uint32_t c)
{
    return nz_hash(a ^ nz_hash(b ^ nz_hash(c + 0x9e3779b9u)));
}

/* uniform in [0, 1) */
static inline float nz_unit(uint32_t h) { return (float)(h >> 8) * (1.0f / 16777216.0f); }

/* Lattice value: one hash of a linear mix (3× cheaper than nz_hash3; good enough for value noise). */
static inline float nz_cell(int32_t x, int32_t y, uint32_t seed)
{
    return nz_unit(nz_hash((uint32_t)x * 0x8da6b343u ^ (uint32_t)y * 0xd8163841u ^ seed * 0xcb1ab31fu));
}

/* 2-D value noise in [0, 1), smooth (C1) interpolation of a hashed lattice. */
static inline float nz_value(float x, float y, uint32_t seed)
{
    float fx = floorf(x), fy = floorf(y);
    int32_t ix = (int32_t)fx, iy = (int32_t)fy;
    float tx = x - fx, ty = y - fy;
    tx = tx * tx * (3.0f - 2.0f * tx);
    ty = ty * ty * (3.0f - 2.0f * ty);
    float a = nz_cell(ix, iy, seed), b = nz_cell(ix + 1, iy, seed);
    float c = nz_cell(ix, iy + 1, seed), d = nz_cell(ix + 1, iy + 1, seed);
    float ab = a + (b - a) * tx, cd = c + (d - c) * tx;
    return ab + (cd - ab) * ty;
}

/* Fractal sum of `oct` octaves from base frequency `freq` (cycles per metre), each octave faded out as its
 * wavelength approaches the footprint; result in about [0, 1), mean 0.5. */
static inline float nz_fbm(float x, float y, float freq, int oct, float fp, uint32_t seed)
{
    float sum = 0, norm = 0, amp = 1;
    for (int o = 0; o < oct; o++) {
        float k = freq * fp; /* cycles per pixel */
        float w = k < 0.25f ? 1.0f : (k > 0.6f ? 0.0f : (0.6f - k) * (1.0f / 0.35f));
        if (w > 0) sum += amp * w * (nz_value(x * freq, y * freq, seed + (uint32_t)o * 101u) - 0.5f);
        norm += amp;
        amp *= 0.5f;
        freq *= 2.03f;
    }
    return 0.5f + sum / norm;
}

/* Integral of the periodic indicator "frac(x/period) < duty" from 0 to x. */
static inline float nz_step_int(float x, float period, float duty)
{
    float q = floorf(x / period);
    float r = x - q * period;
    float on = duty * period;
    return q * on + (r < on ? r : on);
}

/* Box-filtered coverage (0..1) of the periodic pulse [phase + k·period, phase + k·period + duty·period) at x,
 * filter width fp. */
static inline float nz_pulse(float x, float period, float duty, float phase, float fp)
{
    x -= phase;
    if (fp < 1e-5f) {
        float r = x - floorf(x / period) * period;
        return r < duty * period ? 1.0f : 0.0f;
    }
    if (fp > period) return duty; /* fully averaged */
    float h = 0.5f * fp;
    return (nz_step_int(x + h, period, duty) - nz_step_int(x - h, period, duty)) / fp;
}

/* Box-filtered coverage of a single interval [a, b) at x. */
static inline float nz_box(float x, float a, float b, float fp)
{
    float h = 0.5f * (fp > 1e-5f ? fp : 1e-5f);
    float lo = nz_max(x - h, a), hi = nz_min(x + h, b);
    return hi > lo ? (hi - lo) / (2.0f * h) : 0.0f;
}

static inline float nz_clamp01(float v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }
static inline float nz_mix(float a, float b, float t) { return a + (b - a) * t; }

#endif
