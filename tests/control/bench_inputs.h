/* bench_inputs.h - the same reference/measurement table for every bench program: built
 * once (constant cost), then cycled, so a longer run adds only control steps. */
#ifndef BENCH_INPUTS_H
#define BENCH_INPUTS_H

#define BENCH_N 4096u

typedef struct bench_inputs {
    double r[BENCH_N];
    double y[BENCH_N];
} bench_inputs;

/* A spin-up/spin-down square wave with +-1 % pseudo-random measurement noise. */
static inline void bench_inputs_init(bench_inputs *b, double speed) {
    unsigned z = 12345u;
    double x = 0.0;
    for (unsigned i = 0; i < BENCH_N; i++) {
        b->r[i] = (i / 1024u) % 2u ? 0.0 : speed;
        x += 0.05 * (b->r[i] - x);
        z = z * 1664525u + 1013904223u;
        b->y[i] = x + 0.01 * speed * ((double)(z >> 8) / 16777216.0 - 0.5);
    }
}

#endif
