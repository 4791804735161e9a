/*
 * fw_gains_sel.h - picks the generated gains for FW_CONTROL_HZ by token pasting, so the
 * rate is a build flag (-DFW_CONTROL_HZ=50|1000) and not an #if ladder.
 *
 * The generated header is build/gen/fw_gains.h; it is included as "gen/fw_gains.h" (with
 * -I$(BUILD)) because firmware/control/fw_gains.h has the same base name.
 */
#ifndef FW_GAINS_SEL_H
#define FW_GAINS_SEL_H

#include "gen/fw_gains.h"

#define FW_PASTE3_(a, b, c)       a##b##c
#define FW_PASTE3(a, b, c)        FW_PASTE3_(a, b, c)
#define FW_GAINS_F32_INIT_FOR(hz) FW_PASTE3(FW_GAINS_F32_, hz, HZ_INIT)
#define FW_GAINS_Q_INIT_FOR(hz)   FW_PASTE3(FW_GAINS_Q_, hz, HZ_INIT)

#define FW_GAINS_F32_INIT FW_GAINS_F32_INIT_FOR(FW_CONTROL_HZ)
#define FW_GAINS_Q_INIT   FW_GAINS_Q_INIT_FOR(FW_CONTROL_HZ)

#endif /* FW_GAINS_SEL_H */
