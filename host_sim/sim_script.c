/*
 * sim_script.c - the scripted roboRIO (see sim_script.h).
 */
#include "sim_script.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int sim_hexval(char c) {
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    c = (char)tolower((unsigned char)c);
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

int sim_parse_frame(const char *text, sim_os_frame *out, const char **why) {
    memset(out, 0, sizeof *out);
    const char *hash = strchr(text, '#');
    if (hash == NULL) {
        *why = "frame: expected ID#DATA";
        return -1;
    }
    size_t idlen = (size_t)(hash - text);
    if (idlen == 0 || idlen > 8) {
        *why = "ID: 1..8 hex digits";
        return -1;
    }
    uint32_t id = 0;
    for (size_t i = 0; i < idlen; i++) {
        int v = sim_hexval(text[i]);
        if (v < 0) {
            *why = "ID: not hex";
            return -1;
        }
        id = (id << 4) | (uint32_t)v;
    }
    if (id > 0x1FFFFFFFu) {
        *why = "ID: wider than 29 bits (allowed 0..1FFFFFFF)";
        return -1;
    }
    out->id = id;
    const char *p = hash + 1;
    unsigned n = 0;
    while (*p) {
        if (*p == '.') {
            p++;
            continue;
        }
        int hi = sim_hexval(p[0]);
        int lo = p[1] ? sim_hexval(p[1]) : -1;
        if (hi < 0 || lo < 0) {
            *why = "DATA: hex byte pairs expected";
            return -1;
        }
        if (n >= 8) {
            *why = "DATA: more than 8 bytes";
            return -1;
        }
        out->data[n++] = (uint8_t)(hi << 4 | lo);
        p += 2;
    }
    out->dlc = (uint8_t)n;
    return 0;
}

static int sim_parse_u64(const char *s, uint64_t *out) {
    if (!isdigit((unsigned char)s[0])) {
        return -1;
    }
    errno = 0;
    char *end = NULL;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno != 0 || *end != '\0') {
        return -1;
    }
    *out = v;
    return 0;
}

int sim_script_load(sim_script *s, const char *path) {
    memset(s, 0, sizeof *s);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "flywheel-sim: --script: cannot open '%s'\n", path);
        return 2;
    }
    s->e = calloc(SIM_SCRIPT_MAX, sizeof *s->e);
    s->active = calloc(SIM_SCRIPT_MAX, sizeof *s->active);
    if (s->e == NULL || s->active == NULL) {
        fclose(f);
        sim_script_free(s);
        fprintf(stderr, "flywheel-sim: out of memory\n");
        return 2;
    }
    char line[512];
    unsigned lineno = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        char *hashc = strstr(line, " #");
        if (line[0] == '#') {
            continue;
        }
        if (hashc) {
            *hashc = '\0';
        }
        char when[128], frame[128], extra[8];
        int k = sscanf(line, "%127s %127s %7s", when, frame, extra);
        if (k <= 0) {
            continue;
        }
        const char *why = NULL;
        sim_script_entry en = {0};
        if (k != 2) {
            why = "expected 'TIME ID#DATA'";
        } else if (s->n >= SIM_SCRIPT_MAX) {
            why = "more than 65536 entries";
        } else if (sim_parse_frame(frame, &en.frame, &why) == 0) {
            char *dash = strchr(when, '-');
            if (dash == NULL) {
                if (sim_parse_u64(when, &en.t0_ms) != 0) {
                    why = "TIME: milliseconds (integer >= 0) or T0-T1/P";
                }
                en.t1_ms = en.t0_ms + 1;
            } else {
                *dash = '\0';
                char *slash = strchr(dash + 1, '/');
                uint64_t per = 0;
                if (slash == NULL) {
                    why = "TIME: T0-T1/P needs /P (period, ms >= 1)";
                } else {
                    *slash = '\0';
                    if (sim_parse_u64(when, &en.t0_ms) != 0) {
                        why = "T0: milliseconds (integer >= 0)";
                    } else if (!strcmp(dash + 1, "end")) {
                        en.t1_ms = SIM_SCRIPT_END;
                    } else if (sim_parse_u64(dash + 1, &en.t1_ms) != 0 || en.t1_ms < en.t0_ms) {
                        why = "T1: milliseconds >= T0, or 'end'";
                    }
                    if (why == NULL &&
                        (sim_parse_u64(slash + 1, &per) != 0 || per < 1 || per > 3600000)) {
                        why = "P: period in [1, 3600000] ms";
                    }
                    en.period_ms = (uint32_t)per;
                }
            }
        }
        if (why != NULL) {
            fprintf(stderr, "%s:%u: %s\n", path, lineno, why);
            fclose(f);
            sim_script_free(s);
            return 2;
        }
        s->e[s->n++] = en;
    }
    fclose(f);
    /* Stable insertion sort by start time: entries starting together keep file order. */
    for (unsigned i = 1; i < s->n; i++) {
        sim_script_entry x = s->e[i];
        unsigned j = i;
        while (j > 0 && s->e[j - 1].t0_ms > x.t0_ms) {
            s->e[j] = s->e[j - 1];
            j--;
        }
        s->e[j] = x;
    }
    return 0;
}

void sim_script_due(sim_script *s, uint64_t t_ms, void (*fn)(const sim_os_frame *, void *),
                    void *ctx) {
    /* Start entries whose t0 has come; keep file order among those due at once. */
    while (s->next < s->n && s->e[s->next].t0_ms <= t_ms) {
        s->active[s->n_active++] = s->next++;
    }
    unsigned keep = 0;
    for (unsigned i = 0; i < s->n_active; i++) {
        const sim_script_entry *en = &s->e[s->active[i]];
        if (t_ms >= en->t1_ms) {
            continue; /* finished: drop from the active list */
        }
        uint64_t since = t_ms - en->t0_ms;
        if (en->period_ms == 0 ? since == 0 : since % en->period_ms == 0) {
            fn(&en->frame, ctx);
        }
        if (en->period_ms != 0 || since == 0) {
            s->active[keep++] = s->active[i];
        }
    }
    s->n_active = keep;
}

void sim_script_free(sim_script *s) {
    free(s->e);
    free(s->active);
    s->e = NULL;
    s->active = NULL;
    s->n = 0;
}
