/* The C side of bench/python.py (issue 33, point 5): the C output's refined controller queried
   on the states in a file, as `Controller.choose(x, current_mode=0)` queries them: for each
   state, swc_init_mode(&s, x, 0) then swc_step(&s, x, &mode) (the first step after an init
   chooses at the symbolic state: the current mode if allowed, else the allowed mode of smallest
   index), -1 where the state is outside the domain or not winning.

     cc -O2 -I DIR bench/python.c DIR/ctrl.c -lm -o harness   (DIR: where `swc synth -o ctrl.c` wrote)
     ./harness states.f64 N decisions.i64                     (N states of SWC_DIM doubles)

   Prints the seconds the N queries took (CLOCK_MONOTONIC, reading the file excluded). */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "ctrl.h"

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s states.f64 N decisions.i64\n", argv[0]);
        return 2;
    }
    long n = strtol(argv[2], NULL, 10);
    if (n <= 0) {
        fprintf(stderr, "N must be positive\n");
        return 2;
    }
    double *x = malloc((size_t)n * SWC_DIM * sizeof *x);
    int64_t *out = malloc((size_t)n * sizeof *out);
    FILE *f = fopen(argv[1], "rb");
    if (!x || !out || !f || fread(x, sizeof *x, (size_t)n * SWC_DIM, f) != (size_t)n * SWC_DIM) {
        fprintf(stderr, "cannot read %ld states from %s\n", n, argv[1]);
        return 1;
    }
    fclose(f);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long i = 0; i < n; i++) {
        struct swc_state s;
        const double *xi = x + i * SWC_DIM;
        int mode = -1;
        if (swc_init_mode(&s, xi, 0) == SWC_OK) {
            int r = swc_step(&s, xi, &mode);
            if (r < 0) {
                mode = -1;
            }
        }
        out[i] = mode;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.6f\n", (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec));
    f = fopen(argv[3], "wb");
    if (!f || fwrite(out, sizeof *out, (size_t)n, f) != (size_t)n) {
        fprintf(stderr, "cannot write %s\n", argv[3]);
        return 1;
    }
    fclose(f);
    free(x);
    free(out);
    return 0;
}
