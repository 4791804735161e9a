/*
 * fil.h - firmware-in-the-loop: a simulated flywheel and a scripted CAN bus behind the HAL,
 * shared verbatim by the QEMU images (fil_target_main.c) and the host build
 * (fil_host_main.c). Per 1 ms tick the port calls fil_before_tick(), the application's
 * fw_isr_tick(), then fil_after_tick().
 */
#ifndef FIL_H
#define FIL_H

#include <stdbool.h>
#include <stdint.h>

#include "hal_can.h"

/* The script (fil_script.c), in ticks (ms) from the start. */
#define FIL_TICKS               2400u  /* length of the run */
#define FIL_SETPOINT_START      100u   /* first setpoint frame */
#define FIL_HEARTBEAT_LAST      1800u  /* last heartbeat: its loss must disable */
#define FIL_FRAME_PERIOD        20u    /* heartbeat and setpoint period (roboRIO default) */
#define FIL_SETPOINT_RAD_S      400.0f /* the reference */
#define FIL_BATTERY_MV          12000u /* a stiff 12 V supply */
#define FIL_MAX_FRAMES_PER_TICK 4u

/* Frames the script puts on the bus at tick k (before the filters). Returns how many. */
unsigned fil_script_frames(uint32_t k, hal_can_frame out[FIL_MAX_FRAMES_PER_TICK]);

/* Plant (fil_plant.c): flywheel with the 1 kHz discretisation of the gains' model, driven
 * by duty * battery voltage, read by a quantising encoder. */
void fil_plant_reset(void);
void fil_plant_step(int32_t duty_q15); /* advance 1 ms with this duty applied */
float fil_plant_velocity(void);        /* rad/s */
int32_t fil_plant_count(void);         /* encoder counts */

/* HAL stand-ins (fil_hal.c) and the run's record. */
typedef struct fil_tick_log {
    uint32_t vel_bits; /* plant velocity after this tick's step, float32 bits */
    int32_t duty;      /* duty the application left applied at the end of the tick */
    uint32_t t_ns;     /* virtual time at the tick's start (target only; 0 on the host) */
} fil_tick_log;

typedef struct fil_status_log {
    uint32_t tick;
    uint32_t xhat_bits; /* status 0: float32 xhat */
    int16_t u_mv;       /* status 0: applied voltage */
    uint8_t state;
    uint8_t faults;
} fil_status_log;

#define FIL_STATUS_MAX 512u

extern fil_tick_log fil_ticks[FIL_TICKS];
extern fil_status_log fil_status[FIL_STATUS_MAX];
extern uint32_t fil_status_n;
extern volatile uint32_t fil_tick_k; /* ticks completed */
extern uint32_t fil_rx_delivered;    /* frames that passed the filters */
extern uint32_t fil_rx_filtered;     /* frames the filters dropped */
extern uint32_t fil_last_accepted;   /* frames delivered in the current tick */

void fil_init(void);
void fil_before_tick(uint32_t t_ns);
void fil_after_tick(void);

/* Port side: deliver queued frames through fw_isr_can_rx (target: by pending the CAN RX
 * interrupt, which preempts the tick; host: by calling fil_deliver_one() until false). */
void fil_port_raise_rx(void);
bool fil_deliver_one(void);
bool fil_deliver_one_pending(void); /* frames still queued for the RX interrupt */

/* Print the record, one line per item, in a format both builds share (test_fil.py). */
void fil_report(void (*puts_fn)(const char *));

#endif /* FIL_H */
