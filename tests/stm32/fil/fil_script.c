/*
 * fil_script.c - the scripted bus: roboRIO heartbeat (enabled, system watchdog set) and a
 * 400 rad/s setpoint every 20 ms, plus frames the filters must drop; the heartbeat stops
 * after FIL_HEARTBEAT_LAST while setpoints keep coming, so only heartbeat loss can disable.
 * IDs from docs/can-protocol.md (device 0).
 */
#include <string.h>

#include "fil.h"

#define FIL_ID_HEARTBEAT     0x01011840u
#define FIL_ID_SETPOINT_DEV0 0x02080400u
#define FIL_ID_SETPOINT_DEV1 0x02080401u /* another controller's setpoint */

static hal_can_frame heartbeat(void) {
    hal_can_frame f = {.id = FIL_ID_HEARTBEAT, .dlc = 8};
    f.data[4] = (1u << 1) | (1u << 4); /* enabled, system watchdog */
    return f;
}

static hal_can_frame setpoint(uint32_t id, float rad_s) {
    hal_can_frame f = {.id = id, .dlc = 4};
    uint32_t bits;
    memcpy(&bits, &rad_s, sizeof bits);
    for (unsigned i = 0; i < 4u; i++) {
        f.data[i] = (uint8_t)(bits >> (8u * i)); /* little-endian */
    }
    return f;
}

unsigned fil_script_frames(uint32_t k, hal_can_frame out[FIL_MAX_FRAMES_PER_TICK]) {
    unsigned n = 0;
    if (k % FIL_FRAME_PERIOD == 0u && k <= FIL_HEARTBEAT_LAST) {
        out[n++] = heartbeat();
    }
    if (k >= FIL_SETPOINT_START && k % FIL_FRAME_PERIOD == 5u) {
        out[n++] = setpoint(FIL_ID_SETPOINT_DEV0, FIL_SETPOINT_RAD_S);
        /* Not for us: a full-speed reverse command to device 1 must never arrive. */
        out[n++] = setpoint(FIL_ID_SETPOINT_DEV1, -500.0f);
    }
    return n;
}
