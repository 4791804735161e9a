/*
 * sim_sysid.h - flywheel-sim --sysid: record quasistatic / dynamic SysId tests.
 */
#ifndef SIM_SYSID_H
#define SIM_SYSID_H

#include "sim_args.h"

/* Write cfg->log_path as CSV "t,voltage,velocity". Returns the process exit status. */
int sim_sysid_run(const sim_config *cfg);

#endif /* SIM_SYSID_H */
