/*
 * api_fuzz.c: a seeded fuzz loop over the generated C API (double and
 * float32), for a host build with -fsanitize=address,undefined and one
 * with clang's -fsanitize=memory.
 * Hand-written, not generated; built and run by validation/target/fuzz.py.
 *
 *     api_fuzz STEPS SEED [selftest-asan | selftest-ubsan | selftest-msan]
 *
 * Every step draws a measurement, a reference and dt from a mix of plain
 * values, extreme finite ones (up to DBL_MAX), NaN/Inf, denormals, signed
 * zeros and raw random bit patterns, sometimes passes a null pointer, and
 * checks the API's contract after the call:
 *   - the return value equals out->status; the output is finite;
 *   - ERR_INPUT is set iff a pointer is null or an input is outside the
 *     header's stated domain in the API's type (NaN, Inf, beyond POS_MAX,
 *     POS_ERR_MAX, PSI_MAX, VEL_MAX, YAW_RATE_MAX, ACC_MAX; dt outside
 *     (0, DT_MAX]); states with huge estimates (a state written from outside,
 *     never reached by steps) make ERR_NUMERIC reachable;
 *   - on an error bit: no condition bit, the state is bit for bit what it
 *     was but for the delay history, which records (tau_last, dt) when st and
 *     dt are valid (the API header's contract), the output is the last valid tau;
 *   - otherwise: state.ctrl finite, tau = ctrl[0:2] = tau_last within the
 *     actuator limits, SATURATED iff a limit is reached, steps + 1, no status
 *     bit beyond the configuration's; the supervisor's mode exactly 0 or 1, the
 *     history shifted with (tau, dt) as its newest period.
 * The configuration's state layout and status bits come from fuzz_state.h
 * (validation/host/state_header.py, written next to the build).
 * Prints one summary line per precision; exits 1 at the first violation.
 * selftest-asan / selftest-ubsan / selftest-msan commit a deliberate bug
 * (a read past a stack array, a signed overflow, a branch on an
 * uninitialised value) instead: the sanitizer of the build must abort.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_state.h"
#include "uuv_dsmc_api.h"
#include "uuv_dsmc_f32_api.h"

typedef char state_size_check[(FUZZ_N_STATE == (int)(sizeof(((uuv_dsmc_state *)0)->ctrl) / sizeof(double))) ? 1 : -1];

static uint64_t rng_state;

static uint64_t next_u64(void) { /* xorshift64* */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ull;
}

static double uniform(double lo, double hi) { return lo + (hi - lo) * (double)(next_u64() >> 11) * 0x1.0p-53; }

static const double specials[] = {
    0.0, -0.0, 1.0, -1.0, NAN, -NAN, INFINITY, -INFINITY,
    5e-324, -5e-324, 2.2250738585072014e-308, 1.401298464324817e-45, -1.1754942e-38, 1.1754943508222875e-38,
    3.4028234663852886e38, -3.4028234663852886e38, 3.5e38, 1e19, -1e30, 1e300, -1.7976931348623157e308,
    0.05, 0.0025, 2000.0, -1000.0, 3.141592653589793, 1.5707963267948966,
};

/* A value for any input: the mix described above. */
static double draw(void) {
    uint64_t bits;
    uint32_t fbits;
    double d;
    float f;
    switch (next_u64() % 10u) {
    case 0: case 1: case 2: case 3: return uniform(-100.0, 100.0);
    case 4: return specials[next_u64() % (sizeof specials / sizeof specials[0])];
    case 5: bits = next_u64(); memcpy(&d, &bits, sizeof d); return d;               /* any double pattern */
    case 6: fbits = (uint32_t)next_u64(); memcpy(&f, &fbits, sizeof f); return (double)f; /* any float pattern */
    case 7: return (next_u64() & 1u ? 1.0 : -1.0) * pow(10.0, uniform(3.0, 308.0));  /* huge, finite */
    case 8: return (next_u64() & 1u ? 1.0 : -1.0) * pow(10.0, uniform(-323.0, -30.0)); /* tiny, denormal */
    default: return uniform(-1e4, 1e4);
    }
}

/* Ranges of plain values: x y psi u v r, xd yd xd_dot yd_dot xd_ddot yd_ddot. */
static const double plain[12] = {50.0, 50.0, 10.0, 3.0, 1.0, 1.0, 50.0, 50.0, 3.0, 3.0, 0.5, 0.5};

static double draw_dt(void) { return next_u64() % 5u < 3u ? uniform(1e-6, 0.05) : draw(); }

static int violations;
#define CHECK(cond, ...)                                                         \
    do {                                                                         \
        if (!(cond)) {                                                           \
            fprintf(stderr, "violation at step %lu: %s: ", (unsigned long)k, #cond); \
            fprintf(stderr, __VA_ARGS__);                                        \
            fprintf(stderr, "\n");                                               \
            violations++;                                                        \
            return 1;                                                            \
        }                                                                        \
    } while (0)

/* One fuzz loop per precision, written once. */
#define WITHIN(x, lim) ((x) >= -(lim) && (x) <= (lim)) /* false for NaN */
#define DEFINE_FUZZ(NAME, P, PP, REAL, LOG10_MAX_, DT_MAX_, TAU_U_LO_, TAU_U_MAX_, TAU_R_MAX_)                         \
    static int NAME(unsigned long steps) {                                                                              \
        P##_state st, before, expected;                                                                                 \
        P##_measurement m;                                                                                              \
        P##_reference r;                                                                                                \
        P##_output o;                                                                                                   \
        unsigned long k, accepted = 0, err_input = 0, err_numeric = 0, saturated = 0, guarded = 0, nulls = 0;          \
        P##_ctl_init(&st);                                                                                              \
        for (k = 0; k < steps; ++k) {                                                                                   \
            REAL in[12], dt;                                                                                            \
            int i, finite, which_null;                                                                                  \
            uint32_t ret;                                                                                               \
            if (next_u64() % 29u == 0u) P##_ctl_init(&st);                                                              \
            if (next_u64() % 89u == 0u) /* a state far from the origin, still finite */                                \
                for (i = 0; i < FUZZ_N_STATE; ++i) st.ctrl[i] = (REAL)uniform(-5e3, 5e3);                                \
            if (next_u64() % 97u == 0u) /* estimates near the type's largest value: overflow inside the step */         \
                for (i = 2; i < 5; ++i)                                                                                 \
                    st.ctrl[i] = (REAL)((next_u64() & 1u ? 1.0 : -1.0) * pow(10.0, uniform(LOG10_MAX_ - 2.0, LOG10_MAX_))); \
            for (i = 0; i < 12; ++i) {                                                                                  \
                /* most inputs plain, about one in eight from the mix */                                               \
                in[i] = next_u64() % 8u ? (REAL)uniform(-plain[i], plain[i]) : (REAL)draw();                            \
            }                                                                                                           \
            finite = WITHIN(in[0], PP##_POS_MAX) && WITHIN(in[1], PP##_POS_MAX) && WITHIN(in[6], PP##_POS_MAX) &&      \
                     WITHIN(in[7], PP##_POS_MAX) && WITHIN((REAL)(in[0] - in[6]), PP##_POS_ERR_MAX) &&                  \
                     WITHIN((REAL)(in[1] - in[7]), PP##_POS_ERR_MAX) && WITHIN(in[2], PP##_PSI_MAX) &&                  \
                     WITHIN(in[3], PP##_VEL_MAX) && WITHIN(in[4], PP##_VEL_MAX) && WITHIN(in[5], PP##_YAW_RATE_MAX) &&  \
                     WITHIN(in[8], PP##_VEL_MAX) && WITHIN(in[9], PP##_VEL_MAX) && WITHIN(in[10], PP##_ACC_MAX) &&      \
                     WITHIN(in[11], PP##_ACC_MAX); /* in the stated domain */                                           \
            dt = (REAL)draw_dt();                                                                                       \
            m.x = in[0]; m.y = in[1]; m.psi = in[2]; m.u = in[3]; m.v = in[4]; m.r = in[5];                             \
            r.xd = in[6]; r.yd = in[7]; r.xd_dot = in[8]; r.yd_dot = in[9]; r.xd_ddot = in[10]; r.yd_ddot = in[11];     \
            which_null = next_u64() % 211u == 0u ? (int)(next_u64() % 3u) : -1;                                         \
            memcpy(&before, &st, sizeof st);                                                                            \
            memcpy(&expected, &st, sizeof st); /* an error step: st unchanged but for the history's record */          \
            if (FUZZ_DELAY_STEPS > 0 && which_null != 0 && dt == dt && dt > 0 && dt <= DT_MAX_) {                      \
                for (i = FUZZ_HIST; i < FUZZ_HIST + 3 * (FUZZ_DELAY_STEPS - 1); ++i) expected.ctrl[i] = st.ctrl[i + 3];  \
                expected.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 3] = st.tau_last[0];                                  \
                expected.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 2] = st.tau_last[1];                                  \
                expected.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 1] = dt;                                              \
            }                                                                                                           \
            memset(&o, 0xA5, sizeof o);                                                                                 \
            ret = P##_ctl_step(which_null == 0 ? NULL : &st, which_null == 1 ? NULL : &m, which_null == 2 ? NULL : &r,  \
                               dt, &o);                                                                                 \
            nulls += which_null >= 0;                                                                                   \
            CHECK(ret == o.status, "ret %#x, out.status %#x", (unsigned)ret, (unsigned)o.status);                       \
            CHECK(isfinite(o.tau_u) && isfinite(o.tau_r), "output (%g, %g)", (double)o.tau_u, (double)o.tau_r);         \
            {                                                                                                           \
                int bad_input = which_null >= 0 || !finite || !(dt > 0 && dt <= DT_MAX_);                               \
                CHECK(((ret & UUV_DSMC_ERR_INPUT) != 0) == bad_input, "status %#x, bad input %d, dt %g", (unsigned)ret, \
                      bad_input, (double)dt);                                                                           \
            }                                                                                                           \
            CHECK(memcmp(&expected, &st, sizeof st) == 0 || !(ret & UUV_DSMC_ERROR_MASK),                                \
                  "state changed on error %#x (beyond the history's record)", (unsigned)ret);                         \
            CHECK((ret & ~FUZZ_ALL_BITS) == 0u, "undefined status bit: %#x", (unsigned)ret);                             \
            if (ret & UUV_DSMC_ERROR_MASK) {                                                                            \
                CHECK((ret & ~UUV_DSMC_ERROR_MASK) == 0u, "condition bits with an error: %#x", (unsigned)ret);          \
                if (which_null != 0) /* with a null state the output is zero */                                         \
                    CHECK(memcmp(&o.tau_u, &before.tau_last[0], sizeof(REAL)) == 0 &&                                  \
                              memcmp(&o.tau_r, &before.tau_last[1], sizeof(REAL)) == 0,                                 \
                          "output is not the last valid tau");                                                          \
                err_input += (ret & UUV_DSMC_ERR_INPUT) != 0;                                                           \
                err_numeric += (ret & UUV_DSMC_ERR_NUMERIC) != 0;                                                       \
                continue;                                                                                               \
            }                                                                                                           \
            accepted++;                                                                                                 \
            for (i = 0; i < FUZZ_N_STATE; ++i)                                                                           \
                CHECK(isfinite(st.ctrl[i]), "ctrl[%d] = %g after an accepted step", i, (double)st.ctrl[i]);            \
            if (FUZZ_TRACKING >= 0)                                                                                     \
                CHECK(st.ctrl[FUZZ_TRACKING] == 0 || st.ctrl[FUZZ_TRACKING] == 1, "mode %g after an accepted step",    \
                      (double)st.ctrl[FUZZ_TRACKING]);                                                                  \
            if (FUZZ_DELAY_STEPS > 0) {                                                                                 \
                for (i = FUZZ_HIST; i < FUZZ_HIST + 3 * (FUZZ_DELAY_STEPS - 1); ++i)                                    \
                    CHECK(memcmp(&st.ctrl[i], &before.ctrl[i + 3], sizeof(REAL)) == 0, "history not shifted at %d", i);  \
                CHECK(st.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 3] == o.tau_u &&                                      \
                          st.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 2] == o.tau_r &&                                  \
                          st.ctrl[FUZZ_HIST + 3 * FUZZ_DELAY_STEPS - 1] == dt,                                         \
                      "the newest period of the history is not (tau, dt)");                                             \
            }                                                                                                           \
            CHECK(o.tau_u == st.ctrl[0] && o.tau_r == st.ctrl[1], "tau is not ctrl[0:2]");                              \
            CHECK(st.tau_last[0] == o.tau_u && st.tau_last[1] == o.tau_r, "tau_last not updated");                      \
            CHECK(o.tau_u >= TAU_U_LO_ && o.tau_u <= TAU_U_MAX_ && fabs((double)o.tau_r) <= TAU_R_MAX_,                  \
                  "tau (%g, %g) beyond the limits",                                                                     \
                  (double)o.tau_u, (double)o.tau_r);                                                                    \
            CHECK(((ret & UUV_DSMC_SATURATED) != 0) ==                                                                  \
                      (o.tau_u >= TAU_U_MAX_ || o.tau_u <= TAU_U_LO_ || fabs((double)o.tau_r) >= TAU_R_MAX_),           \
                  "SATURATED %d with tau (%g, %g)", (ret & UUV_DSMC_SATURATED) != 0, (double)o.tau_u, (double)o.tau_r); \
            CHECK(st.steps == before.steps + 1u && st.status == ret, "steps/status bookkeeping");                       \
            saturated += (ret & UUV_DSMC_SATURATED) != 0;                                                               \
            guarded += (ret & UUV_DSMC_SINGULAR_GUARD) != 0;                                                            \
        }                                                                                                               \
        printf("%s: steps %lu accepted %lu err_input %lu err_numeric %lu saturated %lu singular_guard %lu nulls %lu\n",  \
               #P, steps, accepted, err_input, err_numeric, saturated, guarded, nulls);                                 \
        return 0;                                                                                                       \
    }

#define M64(name) UUV_DSMC_##name
#define M32(name) UUV_DSMC_F32_##name
DEFINE_FUZZ(fuzz_f64, uuv_dsmc, UUV_DSMC, double, 308.25, UUV_DSMC_DT_MAX, FUZZ_TAU_U_LO(M64), UUV_DSMC_TAU_U_MAX,
            UUV_DSMC_TAU_R_MAX)
DEFINE_FUZZ(fuzz_f32, uuv_dsmc_f32, UUV_DSMC_F32, float, 38.5, UUV_DSMC_F32_DT_MAX, FUZZ_TAU_U_LO(M32),
            UUV_DSMC_F32_TAU_U_MAX, UUV_DSMC_F32_TAU_R_MAX)

/* Deliberate bugs, to show that the sanitizers are on in this build. */
static int selftest(const char *kind) {
    volatile int index = 4, big = 2147483647; /* a[4]: one past the end */
    int a[4] = {1, 2, 3, 4};
    int *volatile p = a; /* opaque to the compiler: only AddressSanitizer knows the bounds */
    double unset[2];
    double *volatile q = unset; /* keeps the read: the compiler may not assume anything of it */
    if (strcmp(kind, "selftest-asan") == 0) return p[index]; /* past the end: stack-buffer-overflow */
    if (strcmp(kind, "selftest-ubsan") == 0) return big + 1;      /* signed integer overflow */
    if (strcmp(kind, "selftest-msan") == 0) return q[1] > 0.0;    /* a branch on a value never written */
    fprintf(stderr, "unknown self-test %s\n", kind);
    return 2;
}

int main(int argc, char **argv) {
    unsigned long steps = argc > 1 ? strtoul(argv[1], NULL, 10) : 100000ul;
    rng_state = argc > 2 ? strtoull(argv[2], NULL, 10) | 1u : 20150622u;
    if (argc > 3) return selftest(argv[3]);
    if (fuzz_f64(steps) != 0) return 1;
    if (fuzz_f32(steps) != 0) return 1;
    return violations == 0 ? 0 : 1;
}
