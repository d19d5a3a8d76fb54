/*
 * bench_driver.c: tight-loop timing driver for one controller step implementation.
 *
 * Hand-written (not generated), used by validation/bench.py. Compiled once per
 * implementation, with the implementation's C file as a separate translation
 * unit (no link-time optimisation: the step cannot be inlined into the loop,
 * as in a user's program linking the library), and with
 *   -DREAL=double|float   the implementation's casadi_real
 *   -DSTEP=name           its entry point, CasADi's calling convention
 *                         int STEP(const REAL **arg, REAL **res, int *iw, REAL *w, int mem)
 *                         with arg = (eta[3], nu[3], ctrl[5], ref[6], dt[1]),
 *                         res = (ctrl_next[5], tau[2]).
 *
 * Inputs: a file of M rows of 18 doubles (eta, nu, ctrl, ref, dt), converted
 * once to REAL; argument pointer arrays are precomputed per row, so the loop
 * body is one call plus one load and add of the result (kept in a checksum
 * that is printed, so nothing can be optimised away).
 *
 *   bench_driver time  FILE M N R   R repeats of N calls over the ring of M
 *                                   rows; prints "ns_per_call X" per repeat,
 *                                   then "checksum X". Consecutive calls are
 *                                   independent, so the CPU may overlap them:
 *                                   throughput.
 *   bench_driver chain FILE M N R   the same, but each call's input address
 *                                   depends on the previous call's result
 *                                   (through a mask that is 0 at run time but
 *                                   unknown to the compiler), so no call starts
 *                                   before the previous one has finished:
 *                                   latency, as in a control loop where the
 *                                   next step needs this step's output.
 *   bench_driver eval  FILE M OUT   writes M rows of 7 doubles (ctrl_next, tau)
 *   bench_driver count FILE M N     N calls, no clock (for callgrind)
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include <time.h>

#ifndef REAL
#define REAL double
#endif

int STEP(const REAL **arg, REAL **res, int *iw, REAL *w, int mem);

#define ROW 18
#define N_IW 64
#define N_W 1024

static int iw[N_IW];
/* 0, but the compiler cannot know it: makes the next input depend on this output. */
static volatile unsigned long long zero_mask = 0;
static REAL w[N_W];

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int usage(void)
{
    fprintf(stderr, "usage: bench_driver time|chain FILE M N R | eval FILE M OUT | count FILE M N\n");
    return 2;
}

int main(int argc, char **argv)
{
    if (argc < 5) return usage();
    const char *mode = argv[1];
    long m = atol(argv[3]);
    if (m <= 0) return usage();

    double *raw = malloc(sizeof(double) * ROW * (size_t)m);
    REAL *in = malloc(sizeof(REAL) * ROW * (size_t)m);
    const REAL **args = malloc(sizeof(REAL *) * 5 * (size_t)m);
    if (!raw || !in || !args) return 3;
    FILE *f = fopen(argv[2], "rb");
    if (!f || fread(raw, sizeof(double), ROW * (size_t)m, f) != ROW * (size_t)m) {
        fprintf(stderr, "cannot read %ld rows from %s\n", m, argv[2]);
        return 3;
    }
    fclose(f);
    static const int offs[5] = {0, 3, 6, 11, 17};
    for (long i = 0; i < m; ++i) {
        for (int j = 0; j < ROW; ++j) in[i * ROW + j] = (REAL)raw[i * ROW + j];
        for (int k = 0; k < 5; ++k) args[i * 5 + k] = in + i * ROW + offs[k];
    }

    REAL out[7];
    REAL *res[2] = {out, out + 5};

    if (strcmp(mode, "eval") == 0) {
        FILE *o = fopen(argv[4], "wb");
        if (!o) return 3;
        for (long i = 0; i < m; ++i) {
            if (STEP(args + i * 5, res, iw, w, 0) != 0) return 4;
            double d[7];
            for (int j = 0; j < 7; ++j) d[j] = (double)out[j];
            fwrite(d, sizeof(double), 7, o);
        }
        fclose(o);
        return 0;
    }

    if (argc < 5) return usage();
    long n = atol(argv[4]);
    int chained = strcmp(mode, "chain") == 0;
    int timed = chained || strcmp(mode, "time") == 0;
    long reps = timed ? (argc > 5 ? atol(argv[5]) : 1) : 1;
    if (n < 0 || reps < 1 || !(timed || strcmp(mode, "count") == 0)) return usage();
    const unsigned long long mask = zero_mask;

    double checksum = 0.0;
    for (long rep = 0; rep < reps; ++rep) {
        double t0 = timed ? now_ns() : 0.0;
        long j = 0;
        unsigned long long dep = 0;
        for (long i = 0; i < n; ++i) {
            STEP(args + j * 5 + dep, res, iw, w, 0);
            checksum += (double)out[6];
            if (chained) {
                double o = (double)out[6];
                uint64_t bits;
                memcpy(&bits, &o, sizeof bits);
                dep = bits & mask;
            }
            if (++j == m) j = 0;
        }
        if (timed) printf("ns_per_call %.3f\n", n > 0 ? (now_ns() - t0) / (double)n : 0.0);
    }
    printf("checksum %.17g\n", checksum);
    return 0;
}
