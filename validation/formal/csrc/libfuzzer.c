/*
 * libfuzzer.c: a coverage-guided fuzz target of one precision's C API, the API's promises as oracle.
 * Hand-written, not generated; built and run by validation/formal/libfuzzer.py.
 *
 *     clang -fsanitize=fuzzer,address,undefined -DFUZZ_F32 -I generated libfuzzer.c generated/... -lm
 *     clang/gcc -DREPLAY_MAIN ... --coverage: replays files given on the command line (gcov coverage)
 *
 * An input is up to 13 + FUZZ_N_STATE + 2 values of 9 bytes each: a tag byte, then
 * 8 bytes. The tag's low bits choose how the 8 bytes become a value: the raw bit
 * pattern (NaN, Inf, denormals, anything), a value scaled into the input's domain
 * bound (the state entry's box), or scaled to 1.01 times it (the boundary and just
 * beyond). Values 0-12 are the measurement, the reference and dt; the rest, when
 * all present, a controller state (every entry of st.ctrl, then tau_last) scaled
 * into the state box, which makes in-domain steps from any state of a running
 * controller reachable. A last byte (if any) passes some pointers as NULL. The
 * configuration's state layout, box and status bits come from fuzz_state.h
 * (validation/host/state_header.py, written next to the build). dt, when scaled or
 * small, is drawn over (0, DT_MAX] or (0, 0.1 DT_MAX].
 *
 * Each input makes two calls of ctl_step, so that at least half of them take
 * the accepted path: first the same bytes read inside the domain (each tag
 * choosing only between small and scaled into the bound, x - xd and y - yd
 * within POS_ERR_MAX, the state in its box, no NULL), a step the API must
 * accept; then the bytes as above. The target counts the calls, those inside
 * the domain and the accepted steps, and prints them at exit ("fuzz counts: ...").
 *
 * Oracle (any violation aborts, which libFuzzer reports with the input):
 *   - the return value equals out->status; no bit outside the configuration's defined ones;
 *   - ERR_INPUT iff a pointer is NULL or an input is outside the header's domain;
 *   - the output is finite and within the actuator limits;
 *   - on an error: no condition bit, the output the last valid tau, the state byte for byte
 *     unchanged but for the delay history, which records (tau_last, dt) when st and dt are valid
 *     (the API header's contract);
 *   - otherwise: the state finite and inside its box, tau = ctrl[0:2] = tau_last,
 *     SATURATED iff a limit is reached, steps + 1; the supervisor's mode exactly 0 or 1; the
 *     history shifted by one period with (tau, dt) as the newest;
 *   - for a state in the box and inputs in the domain: never ERR_NUMERIC (what Eva proves).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_state.h"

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
#define TAU_U_LO FUZZ_TAU_U_LO(M) /* -TAU_U_MAX, or TAU_U_MIN where options.tau_u_min is set */

/* the measurement, the reference, dt; then the state entries (their box), then tau_last */
#define N_IN 13
#define N_VALUES (N_IN + FUZZ_N_STATE + 2)
typedef char state_size_check[(FUZZ_N_STATE == (int)(sizeof(((P(state) *)0)->ctrl) / sizeof(real))) ? 1 : -1];
static const real bound[N_IN] = {
    M(POS_MAX), M(POS_MAX), M(PSI_MAX), M(VEL_MAX), M(VEL_MAX), M(YAW_RATE_MAX),
    M(POS_MAX), M(POS_MAX), M(VEL_MAX), M(VEL_MAX), M(ACC_MAX), M(ACC_MAX), M(DT_MAX),
};
static const real state_lo[FUZZ_N_STATE] = FUZZ_STATE_LO(M), state_hi[FUZZ_N_STATE] = FUZZ_STATE_HI(M);
static const int kept[FUZZ_N_STATE] = FUZZ_KEPT;

static real lo_of(int k) { return k < N_IN ? -bound[k] : k < N_IN + FUZZ_N_STATE ? state_lo[k - N_IN] : (k == N_VALUES - 2 ? TAU_U_LO : -M(TAU_R_MAX)); }
static real hi_of(int k) { return k < N_IN ? bound[k] : k < N_IN + FUZZ_N_STATE ? state_hi[k - N_IN] : (k == N_VALUES - 2 ? M(TAU_U_MAX) : M(TAU_R_MAX)); }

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

/* One value from 9 bytes; ``inside`` is cleared when a scaled value may lie beyond the box [lo, hi].
 * ``domain``: the tag chooses only among the values inside the domain (small or scaled into it; a state
 * entry only scaled into its box, which need not hold the small values). */
static real value(const uint8_t *p, int k, int *inside, int domain) {
    uint64_t bits;
    double unit, u01, mid, half;
    real raw;
    memcpy(&bits, p + 1, sizeof bits);
    u01 = (double)(bits >> 11) * 0x1.0p-53; /* [0, 1) */
    unit = u01 * 2.0 - 1.0;                 /* [-1, 1) */
    mid = 0.5 * ((double)lo_of(k) + (double)hi_of(k));
    half = 0.5 * ((double)hi_of(k) - (double)lo_of(k));
    if (k == DT && (domain || p[0] % 4u >= 2u)) /* dt over (0, DT_MAX], or (0, 0.1 DT_MAX] (small) */
        return (real)((1.0 - u01) * (double)bound[DT] * (p[0] % 2u ? 1.0 : 0.1));
    switch (domain ? (k < N_IN ? 2u + p[0] % 2u : 3u) : p[0] % 4u) {
    case 0: /* the raw bit pattern of the real type */
        memcpy(&raw, &bits, sizeof raw);
        *inside = 0;
        return raw;
    case 1: /* the boundary region and beyond: +-1.01 half the box around its middle */
        *inside = 0;
        return (real)(mid + unit * 1.01 * half);
    case 2: /* small values, where the guards act (outside a box such as [0, 1]'s when negative) */
        *inside = *inside && unit * 0.1 >= (double)lo_of(k);
        return (real)(unit * 0.1);
    default:
        return (real)(mid + unit * half);
    }
}

/* One call of ctl_step from the input's bytes, read inside the domain or as they are; every promise checked. */
static void one_call(const uint8_t *data, size_t size, int domain) {
    P(state) st, before, expected;
    P(measurement) m;
    P(reference) r;
    P(output) o;
    real in[N_VALUES];
    int i, n = (int)(size / 9u), state_in_box = 1, dummy = 1, dt_valid;
    uint8_t nulls = size % 9u && !domain ? data[size - 1] : 0u;
    uint32_t ret = 0;

    if (n < N_IN) return;
    for (i = 0; i < N_IN; ++i) in[i] = value(data + 9 * i, i, &dummy, domain);
    if (domain) {
        /* the reference within POS_ERR_MAX of the vehicle (0.999: x - xd rounds within it) */
        in[6] = (real)((double)in[0] + 0.999 * (double)M(POS_ERR_MAX) * ((double)in[6] / (double)M(POS_MAX)));
        in[7] = (real)((double)in[1] + 0.999 * (double)M(POS_ERR_MAX) * ((double)in[7] / (double)M(POS_MAX)));
        for (i = 6; i < 8; ++i) in[i] = in[i] > M(POS_MAX) ? M(POS_MAX) : (in[i] < -M(POS_MAX) ? -M(POS_MAX) : in[i]);
    }
    P(ctl_init)(&st);
    if (n >= N_VALUES) {
        for (i = N_IN; i < N_VALUES; ++i) in[i] = value(data + 9 * i, i, &state_in_box, domain);
        for (i = 0; i < FUZZ_N_STATE; ++i) st.ctrl[i] = in[N_IN + i];
        st.tau_last[0] = in[N_VALUES - 2];
        st.tau_last[1] = in[N_VALUES - 1];
    }
    /* the box as the header states it; a state outside is legal input too (written from outside) */
    for (i = N_IN; i < N_VALUES; ++i) state_in_box = state_in_box && in[i] >= lo_of(i) && in[i] <= hi_of(i);
    if (n < N_VALUES) state_in_box = 1;
    dt_valid = in[12] == in[12] && in[12] > 0 && in[12] <= M(DT_MAX);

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
        /* what an error step leaves: st unchanged, but for the history's record of (tau_last, dt) */
        memcpy(&expected, &before, sizeof st);
        if (FUZZ_DELAY_STEPS > 0 && dt_valid) {
            for (i = FUZZ_HIST; i < FUZZ_HIST + 3 * (FUZZ_DELAY_STEPS - 1); ++i) expected.ctrl[i] = before.ctrl[i + 3];
            expected.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 3] = before.tau_last[0];
            expected.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 2] = before.tau_last[1];
            expected.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 1] = in[12];
        }
        if (null && (nulls & 0x0Fu)) {
            if (ret != UUV_DSMC_ERR_INPUT) FAIL("a NULL pointer not refused");
            if (memcmp((nulls & 1u) ? &before : &expected, &st, sizeof st) != 0)
                FAIL("state changed with a NULL pointer (beyond the history's record)");
            return;
        }
        if (ret != o.status) FAIL("return value differs from out->status");
        if (ret & ~FUZZ_ALL_BITS) FAIL("undefined status bit");
        if (((ret & UUV_DSMC_ERR_INPUT) != 0) != !in_domain) FAIL("ERR_INPUT is not 'outside the domain'");
        if (in_domain && state_in_box && (ret & UUV_DSMC_ERR_NUMERIC)) FAIL("ERR_NUMERIC inside the domain and the box");
    }
    /* Finite and within the limits; on an error the output is the state's last tau, which only a state
     * written from outside the API (not in the box) may hold beyond them (then it is checked to be that tau). */
    if (!(ret & UUV_DSMC_ERROR_MASK) || state_in_box) {
        if (!isfinite(o.tau_u) || !isfinite(o.tau_r)) FAIL("non-finite output");
        if (!(o.tau_u >= TAU_U_LO && o.tau_u <= M(TAU_U_MAX)) || !WITHIN(o.tau_r, M(TAU_R_MAX))) FAIL("output beyond the actuator limits");
    }
    if (ret & UUV_DSMC_ERROR_MASK) {
        if (ret & ~UUV_DSMC_ERROR_MASK) FAIL("condition bit with an error");
        if (memcmp(&expected, &st, sizeof st) != 0) FAIL("state changed on error (beyond the history's record)");
        if (memcmp(&o.tau_u, &before.tau_last[0], sizeof(real)) || memcmp(&o.tau_r, &before.tau_last[1], sizeof(real)))
            FAIL("output is not the last valid tau");
        return;
    }
    for (i = 0; i < FUZZ_N_STATE; ++i) if (!isfinite(st.ctrl[i])) FAIL("non-finite state after an accepted step");
    /* a step clamps every entry it integrates into its box from any finite state; the history only
     * moves its entries, so it stays in its box from a state in the box */
    for (i = 0; i < FUZZ_N_STATE; ++i)
        if (kept[i] && (state_in_box || FUZZ_HIST < 0 || i < FUZZ_HIST)
            && !(st.ctrl[i] >= state_lo[i] && st.ctrl[i] <= state_hi[i]))
            FAIL("state outside its box after an accepted step");
    if (FUZZ_TRACKING >= 0 && !(st.ctrl[FUZZ_TRACKING] == 0 || st.ctrl[FUZZ_TRACKING] == 1))
        FAIL("the supervisor's mode is not exactly 0 or 1 after an accepted step");
    if (FUZZ_DELAY_STEPS > 0) {
        for (i = FUZZ_HIST; i < FUZZ_HIST + 3 * (FUZZ_DELAY_STEPS - 1); ++i)
            if (memcmp(&st.ctrl[i], &before.ctrl[i + 3], sizeof(real))) FAIL("the history is not shifted by one period");
        if (st.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 3] != o.tau_u || st.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 2] != o.tau_r
            || st.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 1] != in[12])
            FAIL("the newest period of the history is not (tau, dt)");
    }
    if (o.tau_u != st.ctrl[0] || o.tau_r != st.ctrl[1] || st.tau_last[0] != o.tau_u || st.tau_last[1] != o.tau_r)
        FAIL("tau is not ctrl[0:2] and tau_last");
    if (((ret & UUV_DSMC_SATURATED) != 0) != (o.tau_u >= M(TAU_U_MAX) || o.tau_u <= TAU_U_LO || fabs((double)o.tau_r) >= M(TAU_R_MAX)))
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
