/*
 * libfuzzer.c: a coverage-guided fuzz target of one precision's C API, the API's promises as oracle.
 * Hand-written, not generated; built and run by validation/formal/libfuzzer.py.
 *
 *     clang -fsanitize=fuzzer,address,undefined -DFUZZ_F32 -I generated libfuzzer.c generated/... -lm
 *     clang/gcc -DREPLAY_MAIN ... --coverage: replays files given on the command line (gcov coverage)
 *
 * An input is up to 20 values of 9 bytes each: a tag byte, then 8 bytes. The
 * tag's low bits choose how the 8 bytes become a value: the raw bit pattern
 * (NaN, Inf, denormals, anything), a value scaled into the input's domain
 * bound, or scaled to 1.01 times it (the boundary and just beyond), or a small
 * one (where the guards act); dt, when scaled or small, over (0, DT_MAX] or
 * (0, 0.1 DT_MAX]. Values 0-12 are the measurement, the reference and dt;
 * 13-19, when present, a controller state (tau, estimates, tau_last) scaled
 * into the state box, which makes in-domain steps from any state of a running
 * controller reachable. A last byte (if any) passes some pointers as NULL.
 *
 * Each input makes two calls of ctl_step, so that at least half of them take
 * the accepted path: first the same bytes read inside the domain (each tag
 * choosing only between small and scaled into the bound, x - xd and y - yd
 * within POS_ERR_MAX, the state in its box, no NULL), a step the API must
 * accept; then the bytes as above. The target counts the calls, those inside
 * the domain and the accepted steps, and prints them at exit ("fuzz counts: ...").
 *
 * Oracle (any violation aborts, which libFuzzer reports with the input):
 *   - the return value equals out->status; no bit outside the six defined;
 *   - ERR_INPUT iff a pointer is NULL or an input is outside the header's domain;
 *   - the output is finite and within the actuator limits;
 *   - on an error: no condition bit, the state byte for byte unchanged, the output the last valid tau;
 *   - otherwise: the state finite and inside its box, tau = ctrl[0:2] = tau_last,
 *     SATURATED iff a limit is reached, steps + 1;
 *   - for a state in the box and inputs in the domain: never ERR_NUMERIC (what Eva proves).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef FUZZ_F32
#include "uuv_dsmc_f32_api.h"
#define P(name) uuv_dsmc_f32_##name
#define M(name) UUV_DSMC_F32_##name
typedef float real;
#else
#include "uuv_dsmc_api.h"
#define P(name) uuv_dsmc_##name
#define M(name) UUV_DSMC_##name
typedef double real;
#endif

#define FAIL(what)                                                              \
    do {                                                                        \
        fprintf(stderr, "API promise broken: %s (status %#x)\n", what, (unsigned)ret); \
        abort();                                                                \
    } while (0)

#define WITHIN(x, lim) ((x) >= -(lim) && (x) <= (lim)) /* false for NaN */

static const real bound[20] = {
    M(POS_MAX), M(POS_MAX), M(PSI_MAX), M(VEL_MAX), M(VEL_MAX), M(YAW_RATE_MAX),
    M(POS_MAX), M(POS_MAX), M(VEL_MAX), M(VEL_MAX), M(ACC_MAX), M(ACC_MAX), M(DT_MAX),
    M(TAU_U_MAX), M(TAU_R_MAX), M(F1_HAT_MAX), M(F2_HAT_MAX), M(F3_HAT_MAX), M(TAU_U_MAX), M(TAU_R_MAX),
};

#define DT 12 /* index of dt among the values */

static unsigned long long n_calls, n_inside, n_accepted;

static void print_counts(void) {
    fprintf(stderr, "fuzz counts: calls %llu inside %llu accepted %llu\n", n_calls, n_inside, n_accepted);
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    atexit(print_counts);
    return 0;
}

/* One value from 9 bytes; ``inside`` is cleared when a scaled value may lie beyond the bound.
 * ``domain``: the tag chooses only among the values inside the domain (small or scaled into it). */
static real value(const uint8_t *p, int k, int *inside, int domain) {
    uint64_t bits;
    double unit, u01;
    real raw;
    memcpy(&bits, p + 1, sizeof bits);
    u01 = (double)(bits >> 11) * 0x1.0p-53; /* [0, 1) */
    unit = u01 * 2.0 - 1.0;                 /* [-1, 1) */
    if (k == DT && (domain || p[0] % 4u >= 2u)) /* dt over (0, DT_MAX], or (0, 0.1 DT_MAX] (small) */
        return (real)((1.0 - u01) * (double)bound[DT] * (p[0] % 2u ? 1.0 : 0.1));
    switch (domain ? 2u + p[0] % 2u : p[0] % 4u) {
    case 0: /* the raw bit pattern of the real type */
        memcpy(&raw, &bits, sizeof raw);
        *inside = 0;
        return raw;
    case 1: /* the boundary region and beyond: +-1.01 bound */
        *inside = 0;
        return (real)(unit * 1.01 * (double)bound[k]);
    case 2: /* small values, where the guards act */
        return (real)(unit * 0.1);
    default:
        return (real)(unit * (double)bound[k]);
    }
}

/* One call of ctl_step from the input's bytes, read inside the domain or as they are; every promise checked. */
static void one_call(const uint8_t *data, size_t size, int domain) {
    P(state) st, before;
    P(measurement) m;
    P(reference) r;
    P(output) o;
    real in[20];
    int i, n = (int)(size / 9u), state_in_box = 1, dummy;
    uint8_t nulls = size % 9u && !domain ? data[size - 1] : 0u;
    uint32_t ret = 0;

    if (n < 13) return;
    for (i = 0; i < 13; ++i) in[i] = value(data + 9 * i, i, &dummy, domain);
    if (domain) {
        /* the reference within POS_ERR_MAX of the vehicle (0.999: x - xd rounds within it) */
        in[6] = (real)((double)in[0] + 0.999 * (double)M(POS_ERR_MAX) * ((double)in[6] / (double)M(POS_MAX)));
        in[7] = (real)((double)in[1] + 0.999 * (double)M(POS_ERR_MAX) * ((double)in[7] / (double)M(POS_MAX)));
        for (i = 6; i < 8; ++i) in[i] = in[i] > M(POS_MAX) ? M(POS_MAX) : (in[i] < -M(POS_MAX) ? -M(POS_MAX) : in[i]);
    }
    P(ctl_init)(&st);
    if (n >= 20) {
        for (i = 13; i < 20; ++i) in[i] = value(data + 9 * i, i, &state_in_box, domain);
        for (i = 0; i < 5; ++i) st.ctrl[i] = in[13 + i];
        st.tau_last[0] = in[18];
        st.tau_last[1] = in[19];
    }
    /* the box as the header states it; a state outside is legal input too (written from outside) */
    for (i = 0; i < 7; ++i) state_in_box = state_in_box && WITHIN(in[13 + i], bound[13 + i]);
    if (n < 20) state_in_box = 1;

    m.x = in[0]; m.y = in[1]; m.psi = in[2]; m.u = in[3]; m.v = in[4]; m.r = in[5];
    r.xd = in[6]; r.yd = in[7]; r.xd_dot = in[8]; r.yd_dot = in[9]; r.xd_ddot = in[10]; r.yd_ddot = in[11];
    memcpy(&before, &st, sizeof st);
    memset(&o, 0xA5, sizeof o);
    {
        int in_domain = 1, null = (nulls & 0xF0u) == 0xF0u; /* one input in 16 with a NULL */
        for (i = 0; i < 12; ++i) in_domain = in_domain && WITHIN(in[i], bound[i]);
        in_domain = in_domain && WITHIN((real)(in[0] - in[6]), M(POS_ERR_MAX)) && WITHIN((real)(in[1] - in[7]), M(POS_ERR_MAX));
        in_domain = in_domain && in[12] > 0 && in[12] <= M(DT_MAX);
        if (domain && !(in_domain && state_in_box)) FAIL("the target's own in-domain draw left the domain");
        n_calls += 1;
        n_inside += in_domain && !(null && (nulls & 0x0Fu));
        ret = P(ctl_step)(null && (nulls & 1u) ? NULL : &st, null && (nulls & 2u) ? NULL : &m,
                          null && (nulls & 4u) ? NULL : &r, in[12], null && (nulls & 8u) ? NULL : &o);
        if (null && (nulls & 0x0Fu)) {
            if (ret != UUV_DSMC_ERR_INPUT) FAIL("a NULL pointer not refused");
            if (memcmp(&before, &st, sizeof st) != 0) FAIL("state changed with a NULL pointer");
            return;
        }
        if (ret != o.status) FAIL("return value differs from out->status");
        if (ret & ~0x3Fu) FAIL("undefined status bit");
        if (((ret & UUV_DSMC_ERR_INPUT) != 0) != !in_domain) FAIL("ERR_INPUT is not 'outside the domain'");
        if (in_domain && state_in_box && (ret & UUV_DSMC_ERR_NUMERIC)) FAIL("ERR_NUMERIC inside the domain and the box");
    }
    /* Finite and within the limits; on an error the output is the state's last tau, which only a state
     * written from outside the API (not in the box) may hold beyond them (then it is checked to be that tau). */
    if (!(ret & UUV_DSMC_ERROR_MASK) || state_in_box) {
        if (!isfinite(o.tau_u) || !isfinite(o.tau_r)) FAIL("non-finite output");
        if (!WITHIN(o.tau_u, M(TAU_U_MAX)) || !WITHIN(o.tau_r, M(TAU_R_MAX))) FAIL("output beyond the actuator limits");
    }
    if (ret & UUV_DSMC_ERROR_MASK) {
        if (ret & ~UUV_DSMC_ERROR_MASK) FAIL("condition bit with an error");
        if (memcmp(&before, &st, sizeof st) != 0) FAIL("state changed on error");
        if (memcmp(&o.tau_u, &before.tau_last[0], sizeof(real)) || memcmp(&o.tau_r, &before.tau_last[1], sizeof(real)))
            FAIL("output is not the last valid tau");
        return;
    }
    for (i = 0; i < 5; ++i) if (!isfinite(st.ctrl[i])) FAIL("non-finite state after an accepted step");
    if (!WITHIN(st.ctrl[0], M(TAU_U_MAX)) || !WITHIN(st.ctrl[1], M(TAU_R_MAX)) || !WITHIN(st.ctrl[2], M(F1_HAT_MAX))
        || !WITHIN(st.ctrl[3], M(F2_HAT_MAX)) || !WITHIN(st.ctrl[4], M(F3_HAT_MAX)))
        FAIL("state outside its box after an accepted step");
    if (o.tau_u != st.ctrl[0] || o.tau_r != st.ctrl[1] || st.tau_last[0] != o.tau_u || st.tau_last[1] != o.tau_r)
        FAIL("tau is not ctrl[0:2] and tau_last");
    if (((ret & UUV_DSMC_SATURATED) != 0) != (fabs((double)o.tau_u) >= M(TAU_U_MAX) || fabs((double)o.tau_r) >= M(TAU_R_MAX)))
        FAIL("SATURATED is not 'at a limit'");
    if (st.steps != before.steps + 1u || st.status != ret) FAIL("steps/status bookkeeping");
    n_accepted += 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    one_call(data, size, 1);
    one_call(data, size, 0);
    return 0;
}

#ifdef REPLAY_MAIN
/* Replay files (a libFuzzer corpus) through the target: for a gcov build without libFuzzer. */
int main(int argc, char **argv) {
    static uint8_t buf[4096];
    int k;
    LLVMFuzzerInitialize(&argc, &argv);
    for (k = 1; k < argc; ++k) {
        FILE *f = fopen(argv[k], "rb");
        size_t len;
        if (f == NULL) { perror(argv[k]); return 2; }
        len = fread(buf, 1, sizeof buf, f);
        fclose(f);
        LLVMFuzzerTestOneInput(buf, len);
    }
    return 0;
}
#endif
