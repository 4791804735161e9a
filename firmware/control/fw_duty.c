/*
 * fw_duty.c - voltage command to H-bridge duty with battery compensation:
 * duty = V / V_battery, saturated to +-1, as Q15 (LSB 1/32767, hal_motor.h).
 *
 * A battery reading outside [FW_BATTERY_MIN_MV, FW_BATTERY_MAX_MV] (0 = unknown, a
 * wrapped negative, an open divider) gives duty 0 and FW_DUTY_BATTERY_FAULT: a voltage
 * command cannot be turned into a duty without a trustworthy supply voltage, and
 * nothing here divides by zero. A float command that is NaN or infinite is treated the
 * same way (duty 0, fault): it means the computation upstream is broken.
 */
#include <float.h>

#include "fw_loop.h"

#define FW_DUTY_Q15_MAX    32767
#define FW_DUTY_Q15_PER_MV 32767000u /* Q15 full scale per volt, times 1000 mV */

static int fw_battery_ok(uint32_t battery_mv) {
    return battery_mv >= FW_BATTERY_MIN_MV && battery_mv <= FW_BATTERY_MAX_MV;
}

fw_duty_status fw_duty_f32(float volts, uint32_t battery_mv, int32_t *duty_q15) {
    *duty_q15 = 0;
    /* NaN fails every comparison, so both bounds are written as "inside". */
    if (!fw_battery_ok(battery_mv) || !(volts <= FLT_MAX && volts >= -FLT_MAX)) {
        return FW_DUTY_BATTERY_FAULT;
    }
    /* 32767000 and battery_mv are exact in float; two roundings, relative error 1.2e-7,
     * i.e. < 0.004 LSB at full scale. Clamped before the float -> int conversion. */
    const float q = volts * ((float)FW_DUTY_Q15_PER_MV / (float)battery_mv);
    if (q >= (float)FW_DUTY_Q15_MAX) {
        *duty_q15 = FW_DUTY_Q15_MAX;
    } else if (q <= -(float)FW_DUTY_Q15_MAX) {
        *duty_q15 = -FW_DUTY_Q15_MAX;
    } else {
        *duty_q15 = q >= 0.0f ? (int32_t)(q + 0.5f) : -(int32_t)(0.5f - q);
    }
    return FW_DUTY_OK;
}

/*
 * Scaling and overflow:
 *   in:  volts raw = V * 2^volt_frac (int32, any value), battery in mV.
 *   out: duty Q15 = round_half_away(32767 * V / V_battery), saturated to +-32767.
 *   Computed exactly on the magnitude: |volts| * 32767000 < 2^31 * 2^25 = 2^56, divided
 *   by battery_mv * 2^volt_frac (< 2^15 * 2^48 = 2^63 for volt_frac <= 48) with
 *   (num + den/2) / den, taken as a shift and a 32-bit division (below). volt_frac > 48:
 *   |V| < 2^-17 V, whose duty rounds to 0.
 */
fw_duty_status fw_duty_q(int32_t volts, uint8_t volt_frac, uint32_t battery_mv, int32_t *duty_q15) {
    *duty_q15 = 0;
    if (!fw_battery_ok(battery_mv)) {
        return FW_DUTY_BATTERY_FAULT;
    }
    if (volt_frac > 48u) {
        return FW_DUTY_OK;
    }
    const int64_t v = volts;
    const uint64_t num = (uint64_t)(v < 0 ? -v : v) * FW_DUTY_Q15_PER_MV;
    const uint64_t den = (uint64_t)battery_mv << volt_frac;
    /* q = floor(n / den) with n = num + den/2 < 2^63, den = mv 2^volt_frac: by nested
     * floors q = floor(floor(n / 2^volt_frac) / mv), and q >= 32768 exactly when
     * floor(n / 2^volt_frac) >= 32768 mv. Below that, n >> volt_frac < 32768 * 30000 < 2^30,
     * so one 32-bit division finishes it: no 64-bit division (a libgcc call on the M3). */
    const uint64_t n_hi = (num + den / 2u) >> volt_frac;
    int32_t q = FW_DUTY_Q15_MAX;
    if (n_hi < (uint64_t)32768u * battery_mv) {
        q = (int32_t)((uint32_t)n_hi / battery_mv); /* < 32768 */
    }
    *duty_q15 = v < 0 ? -q : q;
    return FW_DUTY_OK;
}
