/*
 * harness.c: processor-in-the-loop harness for the generated controller on
 * QEMU's mps2-an386 (Cortex-M4F). Hand-written, not generated.
 *
 * Built once per precision: -DPIL_F32 for uuv_dsmc_f32 (float), else
 * uuv_dsmc (double, software floating point on this FPU). The input vectors
 * come from pil_inputs.c, written into the build folder by validation/target/pil_inputs.py:
 * PIL_N rows of PIL_WORDS words (the first PIL_N_RECORDED from a closed-loop
 * run, then edge cases), the bit patterns of
 *     eta[3] nu[3] ctrl[PIL_N_CTRL] ref[6] dt
 * in the controller's own type, so NaN, Inf and denormals arrive exactly
 * (PIL_N_CTRL: the configuration's whole controller state, 5 for the paper's law).
 *
 * Output on the semihosting console, one record a line, numbers in hex
 * (the bit patterns of the results, so parsing is exact; floats never go
 * through printf):
 *   A i status tau_u tau_r ctrl[N]   ctl_step(state = row's ctrl) -> out, state
 *   S i ret ctrl_next[N] tau[2]       raw NAME_step
 *   K iterations ticks                SysTick ticks of a 2-instruction loop
 *   T name calls total_ticks max_ticks over the first PIL_N_RECORDED rows (API
 *                                    and raw step, libm calls, null stand-ins);
 *                                    NAME_all: the same over all rows
 *   C i ctl step step_status          ticks of each call of row i
 *   M name bytes                      deepest stack use of ctl_step (painted stack)
 *                                    over the recorded rows, then over all rows
 *   END
 * Timing: SysTick on the core clock, 24 bits, no interrupt; with QEMU's
 * -icount shift=0 a tick is 40 instructions (checked by the K line). The
 * same loop times the controller and a null function with its signature,
 * so the difference is the controller's own instructions.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "pil_inputs.h"
#include "pil_startup.h"

#include "pil_precision.h"

typedef P(real) real_t;
typedef P(state) state_t;
typedef P(measurement) meas_t;
typedef P(reference) ref_t;
typedef P(output) out_t;
typedef uint32_t (*ctl_fn)(state_t *, const meas_t *, const ref_t *, real_t, out_t *);
typedef int (*step_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);

/* Stand-ins with the controller's signatures, in their own file (null_step.c). */
uint32_t NULL_CTL(state_t *st, const meas_t *m, const ref_t *r, real_t dt, out_t *o);
int NULL_STEP(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem);

extern void initialise_monitor_handles(void);

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define TICKS(a, b) (((a) - (b)) & 0x00FFFFFFu) /* SysTick counts down */
#define BARRIER() __asm__ volatile("" ::: "memory")

#define STACK_PAINT_WORDS 2048u /* 8 KB below the caller's SP */
#define STACK_PATTERN 0xA5C3E187u

static void systick_start(void) {
    SYST_CSR = 0u;
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 0x5u; /* enable, core clock, no interrupt */
}

static void load_row(uint32_t i, real_t v[PIL_WORDS]) { memcpy(v, pil_in[i], sizeof(real_t) * PIL_WORDS); }

static void to_api(const real_t v[PIL_WORDS], meas_t *m, ref_t *r, state_t *st) {
    int k;
    m->x = v[0]; m->y = v[1]; m->psi = v[2];
    m->u = v[3]; m->v = v[4]; m->r = v[5];
    r->xd = v[PIL_REF]; r->yd = v[PIL_REF + 1]; r->xd_dot = v[PIL_REF + 2];
    r->yd_dot = v[PIL_REF + 3]; r->xd_ddot = v[PIL_REF + 4]; r->yd_ddot = v[PIL_REF + 5];
    P(ctl_init)(st);
    for (k = 0; k < PIL_N_CTRL; ++k) st->ctrl[k] = v[PIL_CTRL + k];
    st->tau_last[0] = v[PIL_CTRL];
    st->tau_last[1] = v[PIL_CTRL + 1];
}

static void print_real(real_t x) {
#ifdef PIL_F32
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    printf(" %08lx", (unsigned long)u);
#else
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    printf(" %08lx%08lx", (unsigned long)(u >> 32), (unsigned long)(u & 0xFFFFFFFFu));
#endif
}

static void results(void) {
    uint32_t i;
    int k;
    for (i = 0; i < PIL_N; ++i) {
        real_t v[PIL_WORDS], ctrl_next[PIL_N_CTRL], tau[2];
        const casadi_real *arg[P(step_SZ_ARG)];
        casadi_real *res[P(step_SZ_RES)];
        casadi_int iw[1];
        casadi_real w[1];
        meas_t m;
        ref_t r;
        state_t st;
        out_t o;
        uint32_t status;
        int ret;

        load_row(i, v);
        to_api(v, &m, &r, &st);
        status = P(ctl_step)(&st, &m, &r, v[PIL_DT], &o);
        printf("A %lu %lx", (unsigned long)i, (unsigned long)status);
        print_real(o.tau_u);
        print_real(o.tau_r);
        for (k = 0; k < PIL_N_CTRL; ++k) print_real(st.ctrl[k]);
        printf("\n");

        arg[0] = v; arg[1] = v + 3; arg[2] = v + PIL_CTRL; arg[3] = v + PIL_REF; arg[4] = v + PIL_DT;
        res[0] = ctrl_next; res[1] = tau;
        ret = P(step)(arg, res, iw, w, 0);
        printf("S %lu %d", (unsigned long)i, ret);
        for (k = 0; k < PIL_N_CTRL; ++k) print_real(ctrl_next[k]);
        print_real(tau[0]);
        print_real(tau[1]);
        printf("\n");
    }
}

/* 2 instructions an iteration (subs, bne): the tick-per-instruction check. */
static void calibrate(void) {
    uint32_t n = 100000u, t0, t1;
    register uint32_t c __asm__("r0") = n;
    BARRIER();
    t0 = SYST_CVR;
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(c));
    t1 = SYST_CVR;
    printf("K %lu %lu\n", (unsigned long)n, (unsigned long)TICKS(t0, t1));
}

static __attribute__((noinline)) uint32_t time_ctl(const char *name, ctl_fn f, uint32_t lo, uint32_t hi, uint32_t *per_row) {
    uint32_t i, t0, t1, a, b, d, dmax = 0u;
    BARRIER();
    t0 = SYST_CVR;
    for (i = lo; i < hi; ++i) {
        real_t v[PIL_WORDS];
        meas_t m;
        ref_t r;
        state_t st;
        out_t o;
        load_row(i, v);
        to_api(v, &m, &r, &st);
        BARRIER();
        a = SYST_CVR;
        (void)f(&st, &m, &r, v[PIL_DT], &o);
        b = SYST_CVR;
        BARRIER();
        d = TICKS(a, b);
        if (d > dmax) dmax = d;
        if (per_row != NULL) per_row[i] = d;
    }
    t1 = SYST_CVR;
    printf("T %s %lu %lu %lu\n", name, (unsigned long)(hi - lo), (unsigned long)TICKS(t0, t1), (unsigned long)dmax);
    return dmax;
}

static __attribute__((noinline)) uint32_t time_step(const char *name, step_fn f, uint32_t lo, uint32_t hi, uint32_t *per_row) {
    uint32_t i, t0, t1, a, b, d, dmax = 0u;
    BARRIER();
    t0 = SYST_CVR;
    for (i = lo; i < hi; ++i) {
        real_t v[PIL_WORDS], ctrl_next[PIL_N_CTRL], tau[2], flags[PIL_N_FLAGS];
        const casadi_real *arg[P(step_status_SZ_ARG)];
        casadi_real *res[P(step_status_SZ_RES)];
        casadi_int iw[1];
        casadi_real w[1];
        load_row(i, v);
        arg[0] = v; arg[1] = v + 3; arg[2] = v + PIL_CTRL; arg[3] = v + PIL_REF; arg[4] = v + PIL_DT;
        res[0] = ctrl_next; res[1] = tau; res[2] = flags;
        BARRIER();
        a = SYST_CVR;
        (void)f(arg, res, iw, w, 0);
        b = SYST_CVR;
        BARRIER();
        d = TICKS(a, b);
        if (d > dmax) dmax = d;
        if (per_row != NULL) per_row[i] = d;
    }
    t1 = SYST_CVR;
    printf("T %s %lu %lu %lu\n", name, (unsigned long)(hi - lo), (unsigned long)TICKS(t0, t1), (unsigned long)dmax);
    return dmax;
}

#ifdef PIL_F32
#define SIN sinf
#define COS cosf
#define FMAX fmaxf
#define FMIN fminf
#define SQRT sqrtf
#else
#define SIN sin
#define COS cos
#define FMAX fmax
#define FMIN fmin
#define SQRT sqrt
#endif

/* What the generated body calls, one libm function at a time: per call, over
 * the rows' psi (sin, cos) and vp^2 (sqrt, fmax, fmin), with an identity as
 * the baseline. volatile keeps every call. */
static __attribute__((noinline)) real_t pil_identity(real_t x) { BARRIER(); return x; }

static __attribute__((noinline)) void time_unary(const char *name, real_t (*f)(real_t), int col) {
    uint32_t i, t0, t1;
    volatile real_t sink;
    BARRIER();
    t0 = SYST_CVR;
    for (i = 0; i < PIL_N_RECORDED; ++i) {
        real_t v[PIL_WORDS];
        load_row(i, v);
        sink = f(col >= 0 ? v[col] : v[PIL_REF + 2] * v[PIL_REF + 2] + v[PIL_REF + 3] * v[PIL_REF + 3]);
    }
    t1 = SYST_CVR;
    (void)sink;
    printf("T %s %lu %lu 0\n", name, (unsigned long)PIL_N_RECORDED, (unsigned long)TICKS(t0, t1));
}

static real_t sin_(real_t x) { return SIN(x); }
static real_t cos_(real_t x) { return COS(x); }
static real_t sqrt_(real_t x) { return SQRT(x); }
/* Operands like the guards' (vp_min^2 and -rd_den_min of the default options); only the
 * cost of the call is measured here, so the exact values do not matter. */
static real_t fmax_(real_t x) { return FMAX(x, (real_t)0.0025); }
static real_t fmin_(real_t x) { return FMIN(x, (real_t)-0.05); }

static void time_math(void) {
    time_unary("sin", sin_, 2);
    time_unary("cos", cos_, 2);
    time_unary("sqrt", sqrt_, -1);
    time_unary("fmax", fmax_, -1);
    time_unary("fmin", fmin_, -1);
    time_unary("null_math", pil_identity, 2);
}

/* Paint 8 KB below this frame's SP, call ctl_step, find the deepest word
 * written. No interrupt is enabled, so only the callee writes there. */
static __attribute__((noinline)) uint32_t stack_depth_ctl(uint32_t i) {
    real_t v[PIL_WORDS];
    meas_t m;
    ref_t r;
    state_t st;
    out_t o;
    uint32_t *sp;
    volatile uint32_t *p, *lo;
    load_row(i, v);
    to_api(v, &m, &r, &st);
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    lo = (volatile uint32_t *)sp - STACK_PAINT_WORDS;
    for (p = lo; p < (volatile uint32_t *)sp; ++p) *p = STACK_PATTERN;
    BARRIER();
    (void)P(ctl_step)(&st, &m, &r, v[PIL_DT], &o);
    BARRIER();
    for (p = lo; p < (volatile uint32_t *)sp && *p == STACK_PATTERN; ++p) {
    }
    return (uint32_t)((uintptr_t)sp - (uintptr_t)p);
}

/* Batch totals over the recorded rows (the mean per call); one call at a
 * time over every row (C records; the maximum, and which row). */
static uint32_t ticks_ctl[PIL_N], ticks_step[PIL_N], ticks_status[PIL_N];

static void timing(void) {
    uint32_t i;
    (void)time_ctl("ctl_step", P(ctl_step), 0u, PIL_N_RECORDED, NULL);
    (void)time_ctl("null_ctl", NULL_CTL, 0u, PIL_N_RECORDED, NULL);
    (void)time_step("step", P(step), 0u, PIL_N_RECORDED, NULL);
    (void)time_step("step_status", P(step_status), 0u, PIL_N_RECORDED, NULL);
    (void)time_step("null_step", NULL_STEP, 0u, PIL_N_RECORDED, NULL);
    time_math();
    (void)time_ctl("ctl_step_all", P(ctl_step), 0u, PIL_N, ticks_ctl);
    (void)time_step("step_all", P(step), 0u, PIL_N, ticks_step);
    (void)time_step("step_status_all", P(step_status), 0u, PIL_N, ticks_status);
    for (i = 0; i < PIL_N; ++i) {
        printf("C %lu %lu %lu %lu\n", (unsigned long)i, (unsigned long)ticks_ctl[i], (unsigned long)ticks_step[i],
               (unsigned long)ticks_status[i]);
    }
}

static void stack(void) {
    uint32_t i, d, dmax = 0u;
    for (i = 0; i < PIL_N; ++i) {
        d = stack_depth_ctl(i);
        if (d > dmax) dmax = d;
        if (i + 1u == PIL_N_RECORDED) printf("M ctl_step_recorded %lu\n", (unsigned long)dmax);
    }
    printf("M ctl_step %lu\n", (unsigned long)dmax);
}

int main(void) {
    initialise_monitor_handles();
    systick_start();
    calibrate();
    results();
    timing();
    stack();
    printf("END\n");
    fflush(stdout);
    return 0;
}
