/*
 * fw_loop_q.c - one steady-state LinearSystemLoop step in fixed point.
 *
 * Same order as fw_loop_f32_step (see there). Formats (fw_gains_q):
 *   velocity raw v = rad/s * 2^vel_frac, voltage raw = volts * 2^volt_frac, int32.
 * Every coefficient is applied by fw_q_mul(): 64-bit product (|mul * x| <= 2^62),
 * round half away from zero on the magnitude, result kept in int64.
 */
#include "fw_loop.h"
#include "fw_q.h"

void fw_loop_q_reset(fw_loop_q *loop, int32_t x0) {
    loop->xhat = x0;
    loop->r_prev = x0;
    loop->u = 0;
}

/*
 * Scaling and overflow:
 *   in:  r, y velocity format, any int32. State xhat, r_prev velocity format.
 *   out: u voltage format in [-u_max, u_max] (u_max < 0 is taken as 0).
 *   Differences y - xhat and r - xc are formed in int64 and saturated to int32: exact
 *   whenever |difference| < 2^31 LSB (2^(31 - vel_frac) rad/s), which covers every
 *   reference up to r_max; beyond that u is saturated anyway.
 *   Each coefficient term is rounded once to the output LSB (error <= 1/2 LSB) and is
 *   at most 2^62 in magnitude (fw_q_mul). Sums: xhat + K e < 2^31 + 2^62; the u sum of
 *   three terms uses saturating int64 adds; the predict sum ad xc + bd u < 2^62 + 2^62
 *   because |u| <= u_max < 2^31. Then xhat saturates to int32 and u clamps to +-u_max.
 *   Nothing wraps for any input or any gains.
 */
int32_t fw_loop_q_step(fw_loop_q *loop, const fw_gains_q *g, int32_t r, int32_t y) {
    const int32_t xc =
        fw_q_sat32((int64_t)loop->xhat + fw_q_mul(g->kalman_k, fw_q_sub_sat(y, loop->xhat)));
    const int32_t ed = fw_q_sub_sat(r, xc);
    int64_t usum;
    if (fw_q_shift_ok(g->lqr_k) && fw_q_shift_ok(g->ff_r) && fw_q_shift_ok(g->ff_rprev)) {
        /* each term <= 2^61 in magnitude (fw_q_mul_s1): the plain sum cannot overflow */
        usum = fw_q_mul_s1(g->lqr_k, ed) + fw_q_mul_s1(g->ff_r, r) -
               fw_q_mul_s1(g->ff_rprev, loop->r_prev);
    } else {
        usum = fw_q_add64_sat(fw_q_add64_sat(fw_q_mul(g->lqr_k, ed), fw_q_mul(g->ff_r, r)),
                              -fw_q_mul(g->ff_rprev, loop->r_prev));
    }
    const int32_t u = fw_q_clamp_sym(usum, g->u_max);
    loop->xhat = fw_q_sat32(fw_q_mul(g->ad, xc) + fw_q_mul(g->bd, u));
    loop->r_prev = r;
    loop->u = u;
    return u;
}

/* Correct with y; predict with zero motor current (open bridge), which leaves the estimate
 * unchanged (see fw_loop_f32_observe). Same scaling as the correct of fw_loop_q_step. */
void fw_loop_q_observe(fw_loop_q *loop, const fw_gains_q *g, int32_t y) {
    loop->xhat =
        fw_q_sat32((int64_t)loop->xhat + fw_q_mul(g->kalman_k, fw_q_sub_sat(y, loop->xhat)));
    loop->r_prev = loop->xhat;
    loop->u = 0;
}
