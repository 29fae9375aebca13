/* ah_rng.h — a seeded pseudo-random generator for the sensor models.
 *
 * xoshiro256** (Blackman & Vigna) for uniform bits, seeded through splitmix64,
 * and Box-Muller for normal deviates. The whole generator lives in the caller's
 * struct, so two simulations never share state and a seed replays exactly. */
#ifndef AH_RNG_H
#define AH_RNG_H

#include "aerohook/ah_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint64_t s[4];      /* xoshiro256** state, never all zero */
    double spare;       /* second Box-Muller deviate */
    int has_spare;
} ah_rng_t;

/* Seeds the generator (any seed, 0 included, gives a valid state). */
void ah_rng_seed(ah_rng_t *r, uint64_t seed);
/* 64 uniform random bits. */
uint64_t ah_rng_next(ah_rng_t *r);
/* Uniform in [0, 1), 53-bit resolution. */
double ah_rng_uniform(ah_rng_t *r);
/* Standard normal deviate (Box-Muller, polar-free form). */
double ah_rng_normal(ah_rng_t *r);

#ifdef __cplusplus
}
#endif
#endif /* AH_RNG_H */
