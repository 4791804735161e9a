/*
 * sim_script.h - a scripted roboRIO: frames to put on the bus at given simulated times.
 *
 * One entry a line; '#' starts a comment:
 *   T_MS ID#DATA              one frame at T_MS
 *   T0-T1/P ID#DATA           every P ms for T0 <= t < T1 ("end" for T1: until the run stops)
 * ID is the 29-bit identifier in hex (cansend syntax for extended frames: up to 8 digits),
 * DATA 0..8 bytes as hex pairs, '.' separators allowed ("01011840#0000000012000000").
 */
#ifndef SIM_SCRIPT_H
#define SIM_SCRIPT_H

#include <stdint.h>

#include "sim_os.h"

#define SIM_SCRIPT_MAX 65536u
#define SIM_SCRIPT_END UINT64_MAX

typedef struct sim_script_entry {
    uint64_t t0_ms, t1_ms; /* active for t0 <= t < t1 */
    uint32_t period_ms;    /* 0: once at t0 */
    sim_os_frame frame;
} sim_script_entry;

typedef struct sim_script {
    sim_script_entry *e; /* sorted by t0 (stable) */
    unsigned n;
    unsigned next;    /* first entry not yet started */
    unsigned *active; /* periodic entries already started */
    unsigned n_active;
} sim_script;

/* Parse path. Returns 0, or 2 after printing "FILE:LINE: ..." naming the field to stderr. */
int sim_script_load(sim_script *s, const char *path);

/* Call fn(frame, ctx) for every frame due at t_ms, in order of start time (file order for
 * equal starts). Call with t_ms = 0, 1, 2, ... */
void sim_script_due(sim_script *s, uint64_t t_ms, void (*fn)(const sim_os_frame *, void *),
                    void *ctx);

void sim_script_free(sim_script *s);

/* Parse "ID#DATA" (cansend syntax, extended). Returns 0 or -1 with a reason in why. */
int sim_parse_frame(const char *text, sim_os_frame *out, const char **why);

#endif /* SIM_SCRIPT_H */
