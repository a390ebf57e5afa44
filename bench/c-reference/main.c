/* main.c - the default episode of the plant in closed loop with a fixed window (the human window
 * [1 1 0 0 0] unless --window says otherwise), as `peristalsis simulate --repeat N` runs it: the
 * static start once, then N episodes from it, the last one's final dz printed.
 *
 *   usage: cref [--repeat N] [--window BBBBB] [--trace]
 *   --trace prints, for the first episode, one line a control step: `step T word W dz DZ` (W the
 *   actuator word held during step T, in decimal; DZ the bolus's axial step, %.17g). */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */

#include "plant.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* The largest --repeat: the CLI's work budget is not needed for a benchmark, but a typo should not
 * run for a day. */
#define MAX_REPEAT 10000000L

static int usage(const char *why) {
    fprintf(stderr, "cref: %s\nusage: cref [--repeat N (1..=%ld)] [--window BBBBB (a(i-2)..a(i+2), e.g. 11000)] "
                    "[--trace]\n",
            why, MAX_REPEAT);
    return 2;
}

/* Parses a window in the paper's notation: five characters 0 or 1, a(i-2) first. */
static int parse_window(const char *text, uint32_t *window) {
    if (strlen(text) != 5) {
        return -1;
    }
    *window = 0;
    for (int d = 0; d < 5; d++) {
        if (text[d] == '1') {
            *window |= 1u << d;
        } else if (text[d] != '0') {
            return -1;
        }
    }
    return 0;
}

static double now_seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* One episode from `start` in `state`; returns the bolus's unwrapped axial displacement. */
static double episode(const cref_plant *plant, const cref_state *start, cref_state *state, uint32_t window,
                      int trace) {
    cref_copy(plant, state, start);
    const double z0 = state->bolus_x[2];
    int ring = cref_sense(plant, state);
    for (int t = 0; t < plant->scene.steps; t++) {
        const uint32_t word = cref_actuate(window, ring, plant->scene.rings);
        const double before = state->bolus_x[2];
        cref_step(plant, state, word);
        ring = cref_sense(plant, state);
        if (trace) {
            printf("step %d word %u dz %.17g\n", t, (unsigned)word, state->bolus_x[2] - before);
        }
    }
    return state->bolus_x[2] - z0;
}

int main(int argc, char **argv) {
    long repeat = 1;
    uint32_t window = 0x3; /* [1 1 0 0 0] */
    int trace = 0;
    for (int a = 1; a < argc; a++) {
        if (strcmp(argv[a], "--repeat") == 0 && a + 1 < argc) {
            char *end = NULL;
            repeat = strtol(argv[++a], &end, 10);
            if (*end != '\0' || repeat < 1 || repeat > MAX_REPEAT) {
                return usage("--repeat must be a whole number in 1..=10000000");
            }
        } else if (strcmp(argv[a], "--window") == 0 && a + 1 < argc) {
            if (parse_window(argv[++a], &window) != 0) {
                return usage("--window must be five characters 0 or 1, a(i-2)..a(i+2)");
            }
        } else if (strcmp(argv[a], "--trace") == 0) {
            trace = 1;
        } else {
            return usage("unknown argument");
        }
    }
    static cref_plant plant;
    static cref_state start, state;
    const cref_scene scene = cref_default_scene();
    char error[160];
    if (cref_init(&plant, &start, &scene, error, sizeof error) != 0) {
        fprintf(stderr, "cref: %s\n", error);
        return 1;
    }
    const double clock = now_seconds();
    double final_dz = episode(&plant, &start, &state, window, trace);
    for (long r = 1; r < repeat; r++) {
        final_dz = episode(&plant, &start, &state, window, 0);
    }
    const double wall = now_seconds() - clock;
    printf("final_dz %.17g\nrepeat %ld\nepisode_seconds %.9g\n", final_dz, repeat, wall / (double)repeat);
    return 0;
}
