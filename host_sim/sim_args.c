/*
 * sim_args.c - flywheel-sim's command line: table-driven, every value range-checked.
 */
#include "sim_args.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum sim_opt_kind { OPT_UINT, OPT_DOUBLE, OPT_STR, OPT_FLAG } sim_opt_kind;

typedef struct sim_opt {
    const char *name;
    sim_opt_kind kind;
    double lo, hi; /* inclusive range for numbers */
    const char *meta;
    const char *help;
} sim_opt;

/* Order is the --help order. */
static const sim_opt sim_opts[] = {
    {"--device", OPT_UINT, 0, 62, "N", "FRC CAN device number (default 0)"},
    {"--interface", OPT_STR, 0, 0, "IF", "SocketCAN interface (default vcan0)"},
    {"--mode", OPT_STR, 0, 0, "M",
     "realtime (default: 1 kHz timer) or lockstep (1 ms/tick, max speed)"},
    {"--script", OPT_STR, 0, 0, "FILE",
     "scripted roboRIO: frames sent onto the bus at simulated times"},
    {"--duration", OPT_DOUBLE, 0, 1e6, "S",
     "stop after S simulated seconds (default 0: until SIGINT/SIGTERM)"},
    {"--log", OPT_STR, 0, 0, "FILE", "CSV log (header row names the columns)"},
    {"--log-every", OPT_UINT, 1, 1000000, "N", "log every Nth 1 ms tick (default 1)"},
    {"--stats", OPT_STR, 0, 0, "FILE", "JSON counters written at exit"},
    {"--setpoint-timeout", OPT_UINT, 0, 65535, "MS",
     "firmware setpoint timeout (0: firmware default)"},
    {"--status0-period", OPT_UINT, 0, 65535, "MS", "status 0 period (0: firmware default, 10 ms)"},
    {"--status1-period", OPT_UINT, 0, 65535, "MS", "status 1 period (0: firmware default, 100 ms)"},
    {"--rcvbuf", OPT_UINT, 4096, 268435456, "BYTES", "CAN socket receive buffer (default 4194304)"},
    {"--script-wait", OPT_UINT, 1, 60000, "MS",
     "lockstep: longest wait for a script frame to loop back (1000)"},
    {"--overrun-us", OPT_UINT, 1, 1000000, "US",
     "real time: a tick handler running this long is an overrun (default: one period)"},
    {"--watchdog-exit", OPT_FLAG, 0, 0, NULL,
     "exit with status 3 when the watchdog would reset the MCU"},
    {"--quiet", OPT_FLAG, 0, 0, NULL, "no progress messages"},
    /* plant */
    {"--motor", OPT_STR, 0, 0, "NAME", "motor from tools/gaingen/motors.def (default NEO)"},
    {"--motors", OPT_UINT, 1, 16, "N", "motors in the gearbox (default 2)"},
    {"--gearing", OPT_DOUBLE, 0.01, 1000, "G", "motor turns per flywheel turn (default 1)"},
    {"--inertia", OPT_DOUBLE, 1e-7, 100, "KGM2", "flywheel moment of inertia (default 0.00032)"},
    {"--viscous", OPT_DOUBLE, 0, 10, "NMS",
     "viscous friction at the flywheel, N*m per rad/s (default 2e-5)"},
    {"--coulomb", OPT_DOUBLE, 0, 100, "NM",
     "Coulomb friction at the flywheel, N*m (default 0.004)"},
    {"--battery-v", OPT_DOUBLE, 0, 30, "V", "battery open-circuit voltage (default 12.6)"},
    {"--battery-r", OPT_DOUBLE, 0, 1, "OHM", "battery + wiring resistance (default 0.015)"},
    {"--load-a", OPT_DOUBLE, 0, 500, "A", "other loads on the battery (default 0)"},
    {"--cpr", OPT_UINT, 1, 1000000, "N",
     "encoder counts per flywheel revolution (default: the gains')"},
    {"--enc-noise", OPT_DOUBLE, 0, 100, "COUNTS",
     "std dev of the noise on each encoder latch (default 0.25)"},
    {"--seed", OPT_UINT, 0, 4294967295.0, "N", "noise seed (default 1)"},
    {"--ball", OPT_DOUBLE, 0, 1e6, "T", "a ball passes at T s (repeatable, ascending)"},
    {"--ball-drop", OPT_DOUBLE, 0, 0.99, "F", "fraction of speed a ball takes (default 0.1)"},
    {"--omega0", OPT_DOUBLE, -10000, 10000, "RAD_S", "initial flywheel speed (default 0)"},
    /* sysid */
    {"--sysid", OPT_STR, 0, 0, "TEST",
     "quasistatic or dynamic: record t,voltage,velocity (no CAN)"},
    {"--sysid-ramp", OPT_DOUBLE, 0.01, 100, "V_S", "quasistatic ramp rate (default 1 V/s)"},
    {"--sysid-step", OPT_DOUBLE, 0.1, 30, "V", "dynamic step voltage (default 7 V)"},
    {"--sysid-time", OPT_DOUBLE, 0.01, 1000, "S",
     "longest test per direction (default 10 s quasistatic, 3 s dynamic)"},
    {"--sysid-period", OPT_UINT, 1, 1000, "MS", "sample period of the SysId CSV (default 5 ms)"},
    {"--sysid-direction", OPT_STR, 0, 0, "D", "forward, reverse or both (default both)"},
    {"--help", OPT_FLAG, 0, 0, NULL, "this text"},
};

#define SIM_N_OPTS (sizeof sim_opts / sizeof sim_opts[0])

void sim_args_usage(const char *prog) {
    char motors[512];
    sim_motor_names(motors, sizeof motors);
    printf("usage: %s [options]\n"
           "Runs the flywheel firmware against a simulated flywheel on SocketCAN (see "
           "docs/host_sim.md).\n"
           "  %s --sysid quasistatic|dynamic --log FILE [--seed N] [plant options]\n"
           "records a SysId test instead (no CAN, no firmware).\n\n",
           prog, prog);
    for (unsigned i = 0; i < SIM_N_OPTS; i++) {
        const sim_opt *o = &sim_opts[i];
        char left[48];
        snprintf(left, sizeof left, "%s%s%s", o->name, o->meta ? " " : "", o->meta ? o->meta : "");
        if (o->kind == OPT_UINT || o->kind == OPT_DOUBLE) {
            printf("  %-24s %s [%.10g, %.10g]\n", left, o->help, o->lo, o->hi);
        } else {
            printf("  %-24s %s\n", left, o->help);
        }
    }
    printf(
        "\nMotors: %s\n"
        "Plant: J dw/dt = G Kt I - b w - tau_c sgn(w), I = (V - G w/Kv)/R, V = duty * V_bus,\n"
        "V_bus = V_oc - R_int (duty I + I_load); R, Kv, Kt as WPILib's DCMotor for N motors.\n"
        "Script lines: 'T_MS ID#DATA' (one frame) or 'T0-T1/P ID#DATA' (every P ms, T0 <= t < T1,\n"
        "T1 may be 'end'); ID is 8 hex digits (extended), DATA up to 16 hex digits (cansend "
        "syntax).\n",
        motors);
}

static int sim_bad(const char *name, const char *value, const char *allowed) {
    fprintf(stderr, "flywheel-sim: %s: invalid value '%s' (allowed: %s)\n", name, value, allowed);
    return 2;
}

static int sim_parse_number(const sim_opt *o, const char *value, double *out) {
    char range[96];
    snprintf(range, sizeof range, "%s in [%.10g, %.10g]",
             o->kind == OPT_UINT ? "an integer" : "a number", o->lo, o->hi);
    errno = 0;
    char *end = NULL;
    double v = strtod(value, &end);
    if (value[0] == '\0' || end == NULL || *end != '\0' || errno != 0 || !isfinite(v)) {
        return sim_bad(o->name, value, range);
    }
    if (o->kind == OPT_UINT && v != floor(v)) {
        return sim_bad(o->name, value, range);
    }
    if (v < o->lo || v > o->hi) {
        return sim_bad(o->name, value, range);
    }
    *out = v;
    return 0;
}

static void sim_config_defaults(sim_config *cfg, uint32_t default_cpr) {
    memset(cfg, 0, sizeof *cfg);
    cfg->mode = SIM_MODE_REALTIME;
    cfg->ifname = "vcan0";
    cfg->log_every = 1;
    cfg->rcvbuf = 4194304u;
    cfg->script_wait_ms = 1000u;
    sim_plant_default_params(&cfg->plant);
    cfg->plant.counts_per_rev = default_cpr;
    cfg->sysid_ramp_v_s = 1.0;
    cfg->sysid_step_v = 7.0;
    cfg->sysid_time_s = 0.0; /* per-test default chosen after parsing */
    cfg->sysid_period_ms = 5u;
    cfg->sysid_dirs = 3;
}

static int sim_apply(sim_config *cfg, const sim_opt *o, const char *value) {
    double v = 0.0;
    if (o->kind == OPT_UINT || o->kind == OPT_DOUBLE) {
        int rc = sim_parse_number(o, value, &v);
        if (rc != 0) {
            return rc;
        }
    }
    const char *n = o->name;
    sim_plant_params *p = &cfg->plant;
    if (!strcmp(n, "--device")) {
        cfg->device = (unsigned)v;
    } else if (!strcmp(n, "--interface")) {
        if (value[0] == '\0' || strlen(value) >= 16) {
            return sim_bad(n, value, "an interface name of 1..15 characters");
        }
        cfg->ifname = value;
    } else if (!strcmp(n, "--mode")) {
        if (!strcmp(value, "realtime")) {
            cfg->mode = SIM_MODE_REALTIME;
        } else if (!strcmp(value, "lockstep")) {
            cfg->mode = SIM_MODE_LOCKSTEP;
        } else {
            return sim_bad(n, value, "realtime or lockstep");
        }
    } else if (!strcmp(n, "--script")) {
        cfg->script = value;
    } else if (!strcmp(n, "--duration")) {
        cfg->duration_s = v;
    } else if (!strcmp(n, "--log")) {
        cfg->log_path = value;
    } else if (!strcmp(n, "--log-every")) {
        cfg->log_every = (unsigned)v;
    } else if (!strcmp(n, "--stats")) {
        cfg->stats_path = value;
    } else if (!strcmp(n, "--setpoint-timeout")) {
        cfg->setpoint_timeout_ms = (unsigned)v;
    } else if (!strcmp(n, "--status0-period")) {
        cfg->status0_ms = (unsigned)v;
    } else if (!strcmp(n, "--status1-period")) {
        cfg->status1_ms = (unsigned)v;
    } else if (!strcmp(n, "--rcvbuf")) {
        cfg->rcvbuf = (unsigned)v;
    } else if (!strcmp(n, "--script-wait")) {
        cfg->script_wait_ms = (unsigned)v;
    } else if (!strcmp(n, "--overrun-us")) {
        cfg->overrun_us = (unsigned)v;
    } else if (!strcmp(n, "--watchdog-exit")) {
        cfg->watchdog_exit = true;
    } else if (!strcmp(n, "--quiet")) {
        cfg->quiet = true;
    } else if (!strcmp(n, "--motor")) {
        const sim_motor_spec *m = sim_motor_find(value);
        if (m == NULL) {
            char names[512];
            sim_motor_names(names, sizeof names);
            return sim_bad(n, value, names);
        }
        p->motor = m;
    } else if (!strcmp(n, "--motors")) {
        p->motor_count = (unsigned)v;
    } else if (!strcmp(n, "--gearing")) {
        p->gearing = v;
    } else if (!strcmp(n, "--inertia")) {
        p->j_kg_m2 = v;
    } else if (!strcmp(n, "--viscous")) {
        p->viscous_nm_s = v;
    } else if (!strcmp(n, "--coulomb")) {
        p->coulomb_nm = v;
    } else if (!strcmp(n, "--battery-v")) {
        p->battery_v = v;
    } else if (!strcmp(n, "--battery-r")) {
        p->battery_r_ohm = v;
    } else if (!strcmp(n, "--load-a")) {
        p->load_a = v;
    } else if (!strcmp(n, "--cpr")) {
        p->counts_per_rev = (uint32_t)v;
    } else if (!strcmp(n, "--enc-noise")) {
        p->enc_noise_counts = v;
    } else if (!strcmp(n, "--seed")) {
        p->seed = (uint64_t)v;
    } else if (!strcmp(n, "--ball")) {
        if (p->n_balls >= SIM_MAX_BALLS) {
            return sim_bad(n, value, "at most 64 balls");
        }
        if (p->n_balls > 0 && v < p->ball_t_s[p->n_balls - 1]) {
            return sim_bad(n, value, "times in ascending order");
        }
        p->ball_t_s[p->n_balls++] = v;
    } else if (!strcmp(n, "--ball-drop")) {
        p->ball_drop = v;
    } else if (!strcmp(n, "--omega0")) {
        p->omega0 = v;
    } else if (!strcmp(n, "--sysid")) {
        if (!strcmp(value, "quasistatic")) {
            cfg->sysid_test = SIM_SYSID_QUASISTATIC;
        } else if (!strcmp(value, "dynamic")) {
            cfg->sysid_test = SIM_SYSID_DYNAMIC;
        } else {
            return sim_bad(n, value, "quasistatic or dynamic");
        }
        cfg->mode = SIM_MODE_SYSID;
    } else if (!strcmp(n, "--sysid-ramp")) {
        cfg->sysid_ramp_v_s = v;
    } else if (!strcmp(n, "--sysid-step")) {
        cfg->sysid_step_v = v;
    } else if (!strcmp(n, "--sysid-time")) {
        cfg->sysid_time_s = v;
    } else if (!strcmp(n, "--sysid-period")) {
        cfg->sysid_period_ms = (unsigned)v;
    } else if (!strcmp(n, "--sysid-direction")) {
        if (!strcmp(value, "forward")) {
            cfg->sysid_dirs = 1;
        } else if (!strcmp(value, "reverse")) {
            cfg->sysid_dirs = 2;
        } else if (!strcmp(value, "both")) {
            cfg->sysid_dirs = 3;
        } else {
            return sim_bad(n, value, "forward, reverse or both");
        }
    }
    return 0;
}

int sim_args_parse(sim_config *cfg, int argc, char **argv, uint32_t default_cpr) {
    sim_config_defaults(cfg, default_cpr);
    bool mode_given = false;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        const sim_opt *o = NULL;
        for (unsigned k = 0; k < SIM_N_OPTS; k++) {
            if (strlen(sim_opts[k].name) == len && !strncmp(sim_opts[k].name, arg, len)) {
                o = &sim_opts[k];
                break;
            }
        }
        if (o == NULL) {
            fprintf(stderr, "flywheel-sim: unknown option '%s' (see --help)\n", arg);
            return 2;
        }
        if (!strcmp(o->name, "--help")) {
            sim_args_usage(argv[0]);
            return 1;
        }
        if (!strcmp(o->name, "--mode")) {
            mode_given = true;
        }
        const char *value = NULL;
        if (o->kind == OPT_FLAG) {
            if (eq) {
                fprintf(stderr, "flywheel-sim: %s takes no value\n", o->name);
                return 2;
            }
        } else if (eq) {
            value = eq + 1;
        } else if (i + 1 < argc) {
            value = argv[++i];
        } else {
            fprintf(stderr, "flywheel-sim: %s needs a value (%s)\n", o->name, o->meta);
            return 2;
        }
        int rc = sim_apply(cfg, o, value);
        if (rc != 0) {
            return rc;
        }
    }
    if (cfg->mode == SIM_MODE_SYSID) {
        if (mode_given) {
            fprintf(stderr, "flywheel-sim: --sysid runs without firmware or CAN; drop --mode\n");
            return 2;
        }
        if (cfg->log_path == NULL) {
            fprintf(stderr, "flywheel-sim: --sysid needs --log FILE\n");
            return 2;
        }
        if (cfg->sysid_time_s == 0.0) {
            cfg->sysid_time_s = cfg->sysid_test == SIM_SYSID_QUASISTATIC ? 10.0 : 3.0;
        }
    }
    return 0;
}
