/*
 * fw_loop_f32.c - one steady-state LinearSystemLoop step in single precision.
 *
 * Order (WPILib LinearSystemLoop: setNextR, correct, predict, getU):
 *   correct:  xc = xhat + K (y - xhat)
 *   control:  u  = clamp(Klqr (r - xc) + uff, +-u_max),  uff = (r - Ad r_prev) / Bd
 *   predict:  xhat = Ad xc + Bd u;  r_prev = r
 * The feedforward memory r_prev advances to r even when u saturates, as WPILib's
 * LinearPlantInversionFeedforward.calculate(nextR) does.
 */
#include "fw_loop.h"

void fw_loop_f32_reset(fw_loop_f32 *loop, float x0) {
    loop->xhat = x0;
    loop->r_prev = x0;
    loop->u = 0.0f;
}

/* NaN fails both comparisons; it must not reach the motor. */
static float fw_clamp_u(float u, float u_max) {
    if (u > u_max) {
        return u_max;
    }
    if (u < -u_max) {
        return -u_max;
    }
    if (u != u) {
        return 0.0f;
    }
    return u;
}

float fw_loop_f32_step(fw_loop_f32 *loop, const fw_gains_f32 *g, float r, float y) {
    const float xc = loop->xhat + g->kalman_k * (y - loop->xhat);
    const float uff = g->ff_r * r - g->ff_rprev * loop->r_prev;
    const float u = fw_clamp_u(g->lqr_k * (r - xc) + uff, g->u_max);
    loop->xhat = g->ad * xc + g->bd * u;
    loop->r_prev = r;
    loop->u = u;
    return u;
}
