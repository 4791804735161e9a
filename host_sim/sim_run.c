/*
 * sim_run.c - the host "MCU": firmware + simulated plant + SocketCAN, one thread.
 *
 * Per 1 ms tick k (simulated time t = k ms):
 *   1. the scripted roboRIO's frames due at t go onto the bus through a second, send-only
 *      socket (so they travel through the kernel and the firmware's real filters);
 *   2. every frame waiting on the filtered socket is handed to fw_isr_can_rx() (the RX
 *      "ISR"); in lockstep mode the loop first waits until the script frames of step 1
 *      that pass the filters have come back, so a run is deterministic;
 *   3. fw_isr_tick() runs: it latches the encoder and battery at t and sets the duty;
 *   4. the CSV row for t is written; the plant advances 1 ms with that duty.
 * Lockstep runs as fast as the CPU allows; real time paces the same loop with a 1 kHz
 * timerfd and counts the ticks that started late (deadline misses).
 */
#include "sim_run.h"

#include <stdio.h>
#include <string.h>

#include "fw_app.h"
#include "hal_can.h"
#include "hal_tick.h"
#include "sim_hal.h"
#include "sim_os.h"
#include "sim_plant.h"
#include "sim_script.h"

#ifndef FW_CONTROL_HZ
#error "FW_CONTROL_HZ must be set by the build"
#endif
#ifndef SIM_IMPL_NAME
#error "SIM_IMPL_NAME (\"float\" or \"fixed\") must be set by the build"
#endif

#define SIM_EXPECT_MAX 256u

typedef struct sim_runner {
    const sim_config *cfg;
    sim_plant plant;
    sim_script script;
    bool have_script;
    int tx_h; /* send-only socket of the scripted roboRIO */
    sim_os_frame expect[SIM_EXPECT_MAX];
    unsigned n_expect, expect_head;
    uint64_t script_tx, script_tx_dropped, script_lost, external_rx;
    uint64_t script_to_fw;  /* script frames sent that pass the firmware's filters */
    uint64_t rx_after_stop; /* frames read at shutdown, not given to the firmware */
    uint64_t deadline_misses;
    uint64_t ticks;
    bool stop; /* --watchdog-exit after an expiry */
    FILE *log;
} sim_runner;

static void sim_send_script_frame(const sim_os_frame *f, void *ctx) {
    sim_runner *r = ctx;
    int rc = sim_os_can_send(r->tx_h, f);
    if (rc != 0) {
        r->script_tx_dropped++;
        return;
    }
    r->script_tx++;
    if (sim_hal_filter_match(f->id)) {
        r->script_to_fw++;
        if (r->n_expect < SIM_EXPECT_MAX) {
            r->expect[r->n_expect++] = *f;
        }
    }
}

static bool sim_frame_eq(const sim_os_frame *a, const sim_os_frame *b) {
    return a->id == b->id && a->dlc == b->dlc && memcmp(a->data, b->data, a->dlc) == 0;
}

static void sim_deliver(sim_runner *r, const sim_os_frame *f) {
    if (r->expect_head < r->n_expect && sim_frame_eq(f, &r->expect[r->expect_head])) {
        r->expect_head++;
    } else {
        r->external_rx++;
    }
    hal_can_frame hf;
    hf.id = f->id;
    hf.dlc = f->dlc;
    memcpy(hf.data, f->data, sizeof hf.data);
    fw_isr_can_rx(&hf);
}

static void sim_drain(sim_runner *r) {
    sim_os_frame f;
    while (sim_os_can_recv(sim_hal_state.can_h, &f) == 1) {
        sim_deliver(r, &f);
    }
}

static void sim_log_header(FILE *f) {
    fprintf(f, "t,r,y,xhat,u,battery_v,state,faults,omega_true,v_applied,duty,current_a\n");
}

static void sim_log_row(sim_runner *r, double t) {
    fw_telemetry tm;
    fw_app_get_telemetry(&tm);
    fprintf(r->log, "%.3f,%.4f,%.4f,%.4f,%.4f,%.3f,%u,%u,%.4f,%.4f,%.5f,%.3f\n", t, (double)tm.r,
            (double)tm.y, (double)tm.xhat, (double)tm.u, (double)tm.battery_v, (unsigned)tm.state,
            (unsigned)tm.faults, r->plant.omega, r->plant.v_term,
            (double)sim_hal_state.duty_q15 / (double)HAL_MOTOR_DUTY_MAX, r->plant.current_a);
}

static void sim_tick(sim_runner *r) {
    const sim_config *cfg = r->cfg;
    const uint64_t k = r->ticks;
    sim_hal_state.now_us = k * 1000u;
    if (r->have_script) {
        r->n_expect = 0;
        r->expect_head = 0;
        sim_script_due(&r->script, k, sim_send_script_frame, r);
    }
    sim_drain(r);
    if (cfg->mode == SIM_MODE_LOCKSTEP && r->expect_head < r->n_expect) {
        uint64_t give_up = sim_os_mono_ns() + (uint64_t)cfg->script_wait_ms * 1000000u;
        while (r->expect_head < r->n_expect && !sim_os_stop_requested()) {
            uint64_t now = sim_os_mono_ns();
            if (now >= give_up) {
                r->script_lost += r->n_expect - r->expect_head;
                break;
            }
            int ms = (int)((give_up - now) / 1000000u) + 1;
            if (sim_os_can_wait(sim_hal_state.can_h, ms) == 1) {
                sim_drain(r);
            }
        }
    }
    sim_hal_state.tick_start_ns = cfg->mode == SIM_MODE_REALTIME ? sim_os_mono_ns() : 0;
    fw_isr_tick();
    if (sim_hal_watchdog_expired()) {
        /* A real MCU resets here and comes back with the bridge off. */
        hal_motor_disable();
        fprintf(
            stderr,
            "flywheel-sim: watchdog expired at t=%.3f s (no kick for %u ms): the MCU would reset\n",
            (double)k / 1000.0, (unsigned)sim_hal_state.wd_timeout_ms);
        r->stop = cfg->watchdog_exit;
    }
    if (r->log != NULL && k % cfg->log_every == 0) {
        sim_log_row(r, (double)k / 1000.0);
    }
    sim_plant_advance(&r->plant, 1e-3);
    r->ticks++;
}

static void sim_write_stats(const sim_runner *r, double wall_s) {
    const sim_config *cfg = r->cfg;
    fw_telemetry tm;
    fw_app_get_telemetry(&tm);
    sim_os_can_stats cs;
    sim_os_can_get_stats(sim_hal_state.can_h, &cs);
    double sim_s = (double)r->ticks / 1000.0;
    char buf[2048];
    snprintf(buf, sizeof buf,
             "{\"device\": %u, \"interface\": \"%s\", \"mode\": \"%s\", \"impl\": \"%s\", "
             "\"control_hz\": %u,\n"
             " \"ticks\": %llu, \"fw_ticks\": %u, \"control_steps\": %u, \"sim_time_s\": %.3f, "
             "\"wall_time_s\": %.6f,\n"
             " \"speed_x\": %.1f, \"deadline_misses\": %llu, \"frames_rx\": %llu, \"external_rx\": "
             "%llu,\n"
             " \"rx_after_stop\": %llu, \"kernel_drops\": %llu, \"error_frames\": %llu, "
             "\"frames_tx\": %llu, "
             "\"tx_dropped\": %u,\n"
             " \"script_tx\": %llu, \"script_to_fw\": %llu, \"script_tx_dropped\": %llu, "
             "\"script_lost\": %llu,\n"
             " \"rejected_frames\": %u, \"rx_overflows\": %u, \"overruns\": %u, "
             "\"watchdog_expired\": %u,\n"
             " \"state\": %u, \"faults\": %u, \"omega_true\": %.4f}\n",
             cfg->device, cfg->ifname, cfg->mode == SIM_MODE_LOCKSTEP ? "lockstep" : "realtime",
             SIM_IMPL_NAME, (unsigned)FW_CONTROL_HZ, (unsigned long long)r->ticks,
             (unsigned)tm.ticks, (unsigned)tm.control_steps, sim_s, wall_s,
             wall_s > 0.0 ? sim_s / wall_s : 0.0, (unsigned long long)r->deadline_misses,
             (unsigned long long)cs.rx_frames, (unsigned long long)r->external_rx,
             (unsigned long long)r->rx_after_stop, (unsigned long long)cs.kernel_drops,
             (unsigned long long)cs.error_frames, (unsigned long long)sim_hal_state.tx_frames,
             (unsigned)sim_hal_state.counters.tx_dropped, (unsigned long long)r->script_tx,
             (unsigned long long)r->script_to_fw, (unsigned long long)r->script_tx_dropped,
             (unsigned long long)r->script_lost, (unsigned)tm.rejected_frames,
             (unsigned)tm.rx_overflows, (unsigned)tm.overruns, (unsigned)sim_hal_state.wd_expired,
             (unsigned)tm.state, (unsigned)tm.faults, r->plant.omega);
    if (cfg->stats_path != NULL) {
        FILE *f = fopen(cfg->stats_path, "w");
        if (f == NULL || fputs(buf, f) < 0 || fclose(f) != 0) {
            fprintf(stderr, "flywheel-sim: --stats: cannot write '%s'\n", cfg->stats_path);
        }
    }
    if (!cfg->quiet) {
        fprintf(stderr,
                "flywheel-sim: stopped at t=%.3f s: %llu ticks, %u control steps, %.0fx real time, "
                "rx %llu (kernel drops %llu), tx %llu (dropped %u), deadline misses %llu\n",
                sim_s, (unsigned long long)r->ticks, (unsigned)tm.control_steps,
                wall_s > 0.0 ? sim_s / wall_s : 0.0, (unsigned long long)cs.rx_frames,
                (unsigned long long)cs.kernel_drops, (unsigned long long)sim_hal_state.tx_frames,
                (unsigned)sim_hal_state.counters.tx_dropped,
                (unsigned long long)r->deadline_misses);
    }
}

int sim_run(const sim_config *cfg) {
    static sim_runner r;
    memset(&r, 0, sizeof r);
    r.cfg = cfg;
    r.tx_h = -1;
    sim_plant_init(&r.plant, &cfg->plant);
    const bool realtime = cfg->mode == SIM_MODE_REALTIME;
    sim_hal_setup(&r.plant, cfg->ifname, cfg->rcvbuf, realtime);
    sim_hal_state.overrun_ns = (uint64_t)cfg->overrun_us * 1000u;
    sim_os_catch_signals();

    if (cfg->script != NULL) {
        if (sim_script_load(&r.script, cfg->script) != 0) {
            return 2;
        }
        r.have_script = true;
    }

    fw_app_config ac;
    memset(&ac, 0, sizeof ac);
    ac.device_number = (uint8_t)cfg->device;
    ac.setpoint_timeout_ms = (uint16_t)cfg->setpoint_timeout_ms;
    ac.status0_period_ms = (uint16_t)cfg->status0_ms;
    ac.status1_period_ms = (uint16_t)cfg->status1_ms;
    hal_status st = fw_app_init(&ac);
    if (st != HAL_OK) {
        if (sim_hal_state.err[0] != '\0') {
            fprintf(stderr, "flywheel-sim: %s\n", sim_hal_state.err);
        } else {
            fprintf(stderr, "flywheel-sim: firmware init failed (hal_status %d)\n", (int)st);
        }
        return 2;
    }
    if (r.have_script) {
        char err[320];
        r.tx_h = sim_os_can_open(cfg->ifname, NULL, 0, 0, err, sizeof err);
        if (r.tx_h < 0) {
            fprintf(stderr, "flywheel-sim: %s\n", err);
            return 2;
        }
    }
    if (hal_tick_start(FW_TICK_HZ) != HAL_OK) {
        fprintf(stderr, "flywheel-sim: hal_tick_start(%u) refused\n", (unsigned)FW_TICK_HZ);
        return 2;
    }
    if (cfg->log_path != NULL) {
        r.log = fopen(cfg->log_path, "w");
        if (r.log == NULL) {
            fprintf(stderr, "flywheel-sim: --log: cannot write '%s'\n", cfg->log_path);
            return 2;
        }
        static char logbuf[1 << 16];
        setvbuf(r.log, logbuf, _IOFBF, sizeof logbuf);
        sim_log_header(r.log);
    }
    if (realtime) {
        char err[160];
        if (sim_os_timer_start(1000000u, err, sizeof err) != 0) {
            fprintf(stderr, "flywheel-sim: %s\n", err);
            return 2;
        }
    }
    if (!cfg->quiet) {
        fprintf(stderr, "flywheel-sim: ready: device %u on %s, %s, %s %u Hz\n", cfg->device,
                cfg->ifname, realtime ? "real time" : "lockstep", SIM_IMPL_NAME,
                (unsigned)FW_CONTROL_HZ);
    }

    const uint64_t end_ticks =
        cfg->duration_s > 0.0 ? (uint64_t)(cfg->duration_s * 1000.0 + 0.5) : UINT64_MAX;
    const uint64_t start_ns = sim_os_mono_ns();
    while (r.ticks < end_ticks && !r.stop && !sim_os_stop_requested()) {
        if (!realtime) {
            sim_tick(&r);
            continue;
        }
        uint64_t n = sim_os_timer_wait();
        if (n == 0) {
            continue; /* interrupted by a signal */
        }
        r.deadline_misses += n - 1;
        /* Catch up: simulated time stays locked to the wall clock. */
        for (uint64_t i = 0; i < n && r.ticks < end_ticks && !r.stop; i++) {
            sim_tick(&r);
        }
    }
    const double wall_s = (double)(sim_os_mono_ns() - start_ns) / 1e9;
    /* Read what is still queued (the firmware has stopped): the kernel reports socket drops
     * only along with a later frame, so this makes the drop count final. */
    sim_os_frame left;
    const uint64_t drain_end = sim_os_mono_ns() + 1000000000u; /* a bus that never goes quiet */
    do {
        while (sim_os_can_recv(sim_hal_state.can_h, &left) == 1) {
            r.rx_after_stop++;
        }
    } while (sim_os_mono_ns() < drain_end && sim_os_can_wait(sim_hal_state.can_h, 20) == 1);
    int rc = 0;
    if (r.log != NULL && fclose(r.log) != 0) {
        fprintf(stderr, "flywheel-sim: --log: write error on '%s'\n", cfg->log_path);
        rc = 1;
    }
    r.log = NULL;
    hal_motor_disable();
    sim_write_stats(&r, wall_s);
    if (r.have_script) {
        sim_script_free(&r.script);
        sim_os_can_close(r.tx_h);
    }
    sim_os_can_close(sim_hal_state.can_h);
    if (cfg->watchdog_exit && sim_hal_state.wd_expired > 0) {
        return 3;
    }
    return rc;
}
