/* Stand-in until firmware/app lands (mk/40-sim.mk links it only then): --sysid works. */
#include <stdio.h>
#include "sim_run.h"
int sim_run(const sim_config *cfg) {
    (void)cfg;
    fprintf(stderr, "flywheel-sim: built without firmware/app yet; only --sysid works\n");
    return 2;
}
