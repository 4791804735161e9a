/*
 * sim_run.h - the firmware's main loop on the host (lockstep or real time).
 */
#ifndef SIM_RUN_H
#define SIM_RUN_H

#include "sim_args.h"

/* Initialise the firmware on cfg's interface and run until the duration or a signal.
 * Returns the process exit status. */
int sim_run(const sim_config *cfg);

#endif /* SIM_RUN_H */
