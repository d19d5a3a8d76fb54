/*
 * campaign_loop.c: the closed loop of closed_loop.c with what a robustness
 * campaign varies, one call per run: noise drawn, metrics accumulated, traces
 * optional.
 *
 * Hand-written driver (not generated). It links
 *   - the C API of the controller, uuv_dsmc_ctl_step (double) and
 *     uuv_dsmc_f32_ctl_step (float32), as firmware calls it, so every
 *     status bit the API raises is seen per step;
 *   - uuv_plant_p_step and uuv_plant_lag_step, model (1) over one control
 *     period with the plant's coefficients as a run-time vector p (emitted by
 *     validation/sim/campaign_loop.py from symbolic/model.py), the second
 *     behind a first-order actuator lag;
 *   - or, where the run gives one (in->plant), an external plant through the
 *     two calls of uuv_campaign_plant below: a plant FMU's step (fmu_plant.c,
 *     which dlopens the FMU's binary) or a Python plant's (ctypes callbacks).
 *     Noise, delay, metrics and the controller are the same code either way;
 *     the actuator lag is applied here, as its exact mean over the period
 *     (the plant's step holds its input, as an FMU's doStep does).
 * Timing as closed_loop.c: at sample k the controller reads the measurement
 * of X[k - delay] (X[0] before the start) plus noise[k], returns tau[k], held
 * on the plant (or on the actuator lag's input) over [t[k], t[k] + dt] with
 * the disturbance noise lam[k] of (45).
 *
 * Random numbers (disturbance lambda_i of (45), sensor noise) are either
 * given as arrays (lam, noise) or drawn here, per step, from a counter-based
 * generator: number (key, stream, step) is a pure function of its counter, so
 * a run is the same whatever ran before it in the process (any worker count,
 * any chunking) and a replay can rebuild any sample alone
 * (uuv_campaign_gaussian). See campaign_normal below for the method.
 *
 * Per-run metrics are accumulated as the loop runs (uuv_campaign_metric
 * below; validation/campaign/metrics.py turns them into the table's row);
 * the traces X, tau, ctrl, status are written only where the caller passes
 * a buffer (replay, tests), so a campaign run returns no per-sample array.
 *
 * With lam given, noise NULL and noise_std 0, delay 0, inv_lag 0 and the
 * double API this is exactly the loop of closed_loop.c (a test checks the
 * trajectories bit for bit). The controller starts from ctl_init (zero
 * state), the actuator at rest (tau_a = 0). Returns the number of completed
 * steps: n, or the k at which the plant's step k produced a non-finite
 * state; -1 if a generated plant function reports an error. A controller
 * error (an API error bit) is not a stop: the API then holds its last valid
 * output, as on the vehicle, and the bit is counted.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "uuv_dsmc_api.h"
#include "uuv_dsmc_f32_api.h"
#include "uuv_campaign_plant.h"

#define WORK(n) ((n) > 0 ? (n) : 1)

/* ---- counter-based Gaussian numbers ------------------------------------------------------ */

/* SplitMix64's output function (Steele, Lea, Flood 2014; Stafford's mix 13): a bijection of
 * 64-bit words with full avalanche. */
static uint64_t mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

#define GOLDEN 0x9e3779b97f4a7c15ULL
/* Word j of step k is counter (k << 20) | j: 2^20 words a number, 2^44 steps a run. */
#define SUB_BITS 20

/* The key of one stream of a run: run key (a 63-bit seed the run draws from (campaign seed,
 * run id)) and stream index hashed together, once per run. */
static uint64_t stream_key(uint64_t key, int stream) { return mix64(mix64(key) + (uint64_t)(stream + 1) * GOLDEN); }

/* Uniform 64-bit word j of (stream key, step): two nested bijective mixes of key XOR counter,
 * so streams differ by a nonlinear function of the counter, never by a shift of one sequence.
 * cstep = mix64(k << SUB_BITS), shared by every stream at step k (word 0, the common case). */
static uint64_t word(uint64_t skey, uint64_t k, uint64_t j, uint64_t cstep)
{
    return mix64(skey ^ (j == 0 ? cstep : mix64((k << SUB_BITS) | j)));
}

/* Conversions through int64_t: every value fits, and x86-64 converts signed integers in one
 * instruction where unsigned 64-bit needs a branch. */
static double unit53(uint64_t w) { return (double)(int64_t)(w >> 11) * 0x1.0p-53; } /* [0, 1) */

/* x with its sign flipped when bit 0 of r is set, without a branch (a random sign mispredicts half the time). */
static double with_sign(double x, uint64_t r)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    b ^= (r & 1) << 63;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* Ziggurat of Marsaglia & Tsang (2000), 256 layers, 52-bit mantissa, in NumPy's layout
 * (random_standard_normal): exact N(0, 1) by rejection (no inverse CDF, no approximation beyond
 * double rounding). Each attempt takes the next word of the number's counter, so the number
 * stays a pure function of (key, stream, step). */
#define ZIG_R 3.6541528853610088 /* start of the tail */
#define ZIG_V 4.92867323399e-3   /* area of each layer */
static uint64_t zig_k[256];
static double zig_w[256], zig_f[256];

/* Run at library load (one thread): the tables are then read-only. */
__attribute__((constructor)) static void zig_tables(void)
{
    const double m1 = 4503599627370496.0; /* 2^52 */
    double dn = ZIG_R, tn = dn;
    const double q = ZIG_V / exp(-0.5 * dn * dn);
    zig_k[0] = (uint64_t)((dn / q) * m1);
    zig_k[1] = 0;
    zig_w[0] = q / m1;
    zig_w[255] = dn / m1;
    zig_f[0] = 1.0;
    zig_f[255] = exp(-0.5 * dn * dn);
    for (int i = 254; i >= 1; --i) {
        dn = sqrt(-2.0 * log(ZIG_V / dn + exp(-0.5 * dn * dn)));
        zig_k[i + 1] = (uint64_t)((dn / tn) * m1);
        tn = dn;
        zig_f[i] = exp(-0.5 * dn * dn);
        zig_w[i] = dn / m1;
    }
}

static double campaign_normal(uint64_t skey, uint64_t k, uint64_t cstep)
{
    uint64_t j = 0;
    for (;;) {
        uint64_t r = word(skey, k, j++, cstep);
        const int idx = (int)(r & 0xff);
        r >>= 8;
        const int negative = (int)(r & 1);
        const uint64_t rabs = (r >> 1) & 0x000fffffffffffffULL;
        const double x = with_sign((double)(int64_t)rabs * zig_w[idx], r);
        if (rabs < zig_k[idx]) return x; /* inside the layer's rectangle: ~99 % of draws */
        if (idx == 0) {                  /* the tail beyond ZIG_R (Marsaglia 1964) */
            for (;;) {
                const double xx = -log1p(-unit53(word(skey, k, j++, cstep))) / ZIG_R;
                const double yy = -log1p(-unit53(word(skey, k, j++, cstep)));
                if (yy + yy > xx * xx) return negative ? -(ZIG_R + xx) : ZIG_R + xx;
            }
        }
        if ((zig_f[idx - 1] - zig_f[idx]) * unit53(word(skey, k, j++, cstep)) + zig_f[idx] < exp(-0.5 * x * x))
            return x; /* in the wedge under the density */
    }
}

/* The numbers of m streams at step k at once: the m first words are hashed in one straight loop
 * (independent multiplies the CPU overlaps), the ~1 % that miss the rectangles take the full
 * rejection path, which recomputes the same first word: the result is campaign_normal's. */
static void campaign_normals(const uint64_t *skeys, int m, uint64_t k, double *z)
{
    const uint64_t cstep = mix64(k << SUB_BITS);
    uint64_t w[16];
    for (int i = 0; i < m; ++i) w[i] = mix64(skeys[i] ^ cstep);
    for (int i = 0; i < m; ++i) {
        const int idx = (int)(w[i] & 0xff);
        const uint64_t r = w[i] >> 8, rabs = (r >> 1) & 0x000fffffffffffffULL;
        z[i] = rabs < zig_k[idx] ? with_sign((double)(int64_t)rabs * zig_w[idx], r) : campaign_normal(skeys[i], k, cstep);
    }
}

/* n numbers of one stream from step k0 on (replay's arrays, the generator's tests). */
void uuv_campaign_gaussian(uint64_t key, int stream, int64_t k0, int64_t n, double *out)
{
    const uint64_t s = stream_key(key, stream);
    for (int64_t i = 0; i < n; ++i) campaign_normals(&s, 1, (uint64_t)(k0 + i), out + i);
}

/* Streams: disturbance lambda_1..3 are streams 0..2 of the disturbance key, the sensors
 * (x, y, psi, u, v, r) streams 0..5 of the noise key. */
#define N_LAM 3
#define N_SENSORS 6

/* ---- the run's inputs and outputs --------------------------------------------------------- */

/* An external plant: reset to state x0 (x, y, psi, u, v, r; velocities over ground) at time t0
 * for a run of period dt, then one step per period: tau held over [t, t + dt], x_next the state
 * at t + dt, thrust the force and moment the plant's actuators delivered (NaN if it cannot say).
 * Either returns 0, or nonzero for a failure that stops the run (the loop then returns -1). */
typedef struct uuv_campaign_plant {
    void *ctx;
    int (*reset)(void *ctx, const double *x0, double t0, double dt);
    int (*step)(void *ctx, double t, double dt, const double *tau, double *x_next, double *thrust);
} uuv_campaign_plant;

typedef struct {
    int n;               /* control periods */
    double dt;           /* s */
    int delay;           /* control periods of measurement delay, >= 0 */
    double inv_lag;      /* 1/s, 1 / actuator time constant (0: no lag) */
    const double *t;     /* [n+1] sample times */
    const double *ref;   /* [(n+1)*6] reference samples */
    const double *p;     /* [16] plant coefficients, disturbance bias, current (validation/sim/plant.py PLANT_PARAMS) */
    const double *x0;    /* [6] initial plant state */
    const double *lam;   /* [n*3] disturbance noise, or NULL: drawn, lam_std x N(0, 1) */
    uint64_t lam_key;
    double lam_std;
    const double *noise; /* [(n+1)*6] measurement noise, or NULL: drawn, noise_std[i] x N(0, 1) */
    uint64_t noise_key;
    double noise_std[N_SENSORS];
    double t_last;       /* s: samples with t >= t_last form the "last quarter" window */
    double t_half;       /* s: samples with t >= t_half form the "last half" window */
    double reach2;       /* m^2: e^2 below this counts as having reached the path */
    const struct uuv_campaign_plant *plant; /* an external plant, or NULL: the built-in one (p) */
} uuv_campaign_in;

typedef struct { /* every pointer may be NULL */
    double *X;        /* [(n+1)*6] true plant state */
    double *tau;      /* [n*2] controller outputs */
    double *ctrl;     /* [(n+1)*N_CTRL] the whole controller state (uuv_campaign_n_ctrl()), row 0 = the API's
                       * initial state */
    uint32_t *status; /* [n] API status bits */
    double *lam;      /* [n*3] the disturbance noise applied */
    double *metrics;  /* [UUV_CAMPAIGN_N_METRICS] accumulators, below */
    double *thrust;   /* [n*2] what the actuators delivered over each period (external plant: its report) */
} uuv_campaign_out;

/* Accumulators over the completed samples 0..K (true state; e^2 = (x-xd)^2 + (y-yd)^2; "ahead":
 * cos psi_e >= 0, the sign of (cos psi, sin psi).(xd_dot, yd_dot), no angle wrapping) and the
 * completed steps 0..K-1 (tau, status). Order = validation/campaign/metrics.py:ACCUMULATORS. */
enum uuv_campaign_metric {
    M_COMPLETED,     /* K */
    M_N_LAST,        /* samples with t >= t_last */
    M_SUM_E2_LAST,   /* m^2, sum of e^2 over them */
    M_N_HALF,        /* samples with t >= t_half */
    M_SUM_E2_HALF,   /* m^2 */
    M_T_REACH,       /* s, first t with e^2 < reach2 (NaN: never) */
    M_MAX_E2_AFTER,  /* m^2, max e^2 from that sample on (NaN: never) */
    M_AHEAD_LAST,    /* last-window samples with cos psi_e >= 0 */
    M_N_BEHIND,      /* samples with cos psi_e < 0 */
    M_PSI_E_FINAL,   /* rad, |psi - psi_d| wrapped to [0, pi] at sample K */
    M_PEAK_TAU_U,    /* N, max |tau_u| over the steps (NaN: no step) */
    M_PEAK_TAU_R,    /* N m */
    M_TV_TAU_U,      /* N, sum |tau_u[k] - tau_u[k-1]|, tau[-1] = 0 */
    M_TV_TAU_R,      /* N m */
    M_SUM_ABS_TAU_U, /* N, sum |tau_u| */
    M_SUM_ABS_TAU_R, /* N m */
    M_BIT0,          /* steps with status bit 0 (ERR_INPUT) .. bit 5 (SATURATED): six counters */
    M_REV_FIRST = M_BIT0 + 6, /* s, t of the first step with REVERSE (NaN: never) */
    M_REV_LAST,      /* s, t of the last one */
    M_N_LAST_STEPS,  /* steps with t >= t_last */
    M_REV_LAST_STEPS, /* of those, with REVERSE */
    /* The forward supervisor (options.forward; 0 / NaN for a controller without it), counted as the
     * phase-1 harness's shim counted them (validation/forward/csrc/shim_step.inc), error steps skipped: */
    M_BIT6,          /* steps with status bit 6 (APPROACH): steps in approach */
    M_MODE_SWITCHES, /* steps whose mode differs from the one before (ctl_init's mode: approach) */
    M_FIRST_TRACK_T, /* s, t of the first step in track (NaN: never handed over) */
    UUV_CAMPAIGN_N_METRICS
};

int uuv_campaign_n_metrics(void) { return UUV_CAMPAIGN_N_METRICS; }

/* Entries of the controller state the API holds (st.ctrl): 5 for the paper's law, more with forward or
 * delay compensation. out->ctrl holds that many reals a sample. */
#define N_CTRL ((int)(sizeof(((uuv_dsmc_state *)0)->ctrl) / sizeof(((uuv_dsmc_state *)0)->ctrl[0])))
int uuv_campaign_n_ctrl(void) { return N_CTRL; }

static void metrics_start(double *m)
{
    for (int i = 0; i < UUV_CAMPAIGN_N_METRICS; ++i) m[i] = 0.0;
    m[M_T_REACH] = m[M_MAX_E2_AFTER] = m[M_REV_FIRST] = m[M_REV_LAST] = m[M_FIRST_TRACK_T] = NAN;
    m[M_PEAK_TAU_U] = m[M_PEAK_TAU_R] = NAN;
}

static void metrics_sample(double *m, const uuv_campaign_in *in, int k, const double *x)
{
    const double *rk = in->ref + 6 * k;
    const double dx = x[0] - rk[0], dy = x[1] - rk[1];
    const double e2 = dx * dx + dy * dy;
    const int ahead = cos(x[2]) * rk[2] + sin(x[2]) * rk[3] >= 0;
    const double t = in->t[k];
    if (t >= in->t_last) {
        m[M_N_LAST] += 1;
        m[M_SUM_E2_LAST] += e2;
        m[M_AHEAD_LAST] += ahead;
    }
    if (t >= in->t_half) {
        m[M_N_HALF] += 1;
        m[M_SUM_E2_HALF] += e2;
    }
    if (isnan(m[M_T_REACH])) {
        if (e2 < in->reach2) {
            m[M_T_REACH] = t;
            m[M_MAX_E2_AFTER] = e2;
        }
    } else if (e2 > m[M_MAX_E2_AFTER]) {
        m[M_MAX_E2_AFTER] = e2;
    }
    m[M_N_BEHIND] += !ahead;
}

static void metrics_step(double *m, const uuv_campaign_in *in, int k, const double *tau, const double *tau_prev,
                         uint32_t status, int *approach)
{
    const double au = fabs(tau[0]), ar = fabs(tau[1]);
    const double t = in->t[k];
    if (k == 0) {
        m[M_PEAK_TAU_U] = au;
        m[M_PEAK_TAU_R] = ar;
    } else {
        if (au > m[M_PEAK_TAU_U]) m[M_PEAK_TAU_U] = au;
        if (ar > m[M_PEAK_TAU_R]) m[M_PEAK_TAU_R] = ar;
    }
    m[M_TV_TAU_U] += fabs(tau[0] - tau_prev[0]);
    m[M_TV_TAU_R] += fabs(tau[1] - tau_prev[1]);
    m[M_SUM_ABS_TAU_U] += au;
    m[M_SUM_ABS_TAU_R] += ar;
    for (int b = 0; b < 6; ++b) m[M_BIT0 + b] += (status >> b) & 1u;
    const int rev = (status & UUV_DSMC_REVERSE) != 0;
    if (rev) {
        if (isnan(m[M_REV_FIRST])) m[M_REV_FIRST] = t;
        m[M_REV_LAST] = t;
    }
    if (t >= in->t_last) {
        m[M_N_LAST_STEPS] += 1;
        m[M_REV_LAST_STEPS] += rev;
    }
#ifdef UUV_DSMC_APPROACH
    if ((status & UUV_DSMC_ERROR_MASK) == 0u) { /* an error step holds the state: no mode of its own */
        const int now = (status & UUV_DSMC_APPROACH) != 0;
        m[M_BIT6] += now;
        m[M_MODE_SWITCHES] += now != *approach;
        if (!now && isnan(m[M_FIRST_TRACK_T])) m[M_FIRST_TRACK_T] = t;
        *approach = now;
    }
#else
    (void)approach;
#endif
}

static void metrics_end(double *m, const uuv_campaign_in *in, int K, const double *x)
{
    const double *rk = in->ref + 6 * K;
    const double d = x[2] - atan2(rk[3], rk[2]);
    m[M_COMPLETED] = K;
    m[M_PSI_E_FINAL] = fabs(atan2(sin(d), cos(d)));
}

/* ---- one plant period --------------------------------------------------------------------- */

static int all_finite(const double *a, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(a[i])) return 0;
    return 1;
}

/* One plant period: without lag the held tau, else the lag's closed form (xa = X, tau_a). */
static int plant_period(const double *x, double *xa, const double *tau, const double *lam, const double *t,
                        double dt, const double *p, double inv_lag, double *x_next)
{
    if (inv_lag == 0.0) {
        const casadi_real *arg[WORK(uuv_plant_p_step_SZ_ARG)];
        casadi_real *res[WORK(uuv_plant_p_step_SZ_RES)];
        casadi_int iw[WORK(uuv_plant_p_step_SZ_IW)];
        casadi_real w[WORK(uuv_plant_p_step_SZ_W)];
        arg[0] = x; arg[1] = tau; arg[2] = lam; arg[3] = t; arg[4] = &dt; arg[5] = p;
        res[0] = x_next;
        return uuv_plant_p_step(arg, res, iw, w, 0);
    } else {
        const casadi_real *arg[WORK(uuv_plant_lag_step_SZ_ARG)];
        casadi_real *res[WORK(uuv_plant_lag_step_SZ_RES)];
        casadi_int iw[WORK(uuv_plant_lag_step_SZ_IW)];
        casadi_real w[WORK(uuv_plant_lag_step_SZ_W)];
        double next[8];
        for (int i = 0; i < 6; ++i) xa[i] = x[i];
        arg[0] = xa; arg[1] = tau; arg[2] = lam; arg[3] = t; arg[4] = &dt; arg[5] = p; arg[6] = &inv_lag;
        res[0] = next;
        int rc = uuv_plant_lag_step(arg, res, iw, w, 0);
        for (int i = 0; i < 6; ++i) x_next[i] = next[i];
        xa[6] = next[6];
        xa[7] = next[7];
        return rc;
    }
}

/* One period of an external plant. With the actuator lag (inv_lag > 0) it receives the lag's mean over the
 * period, tau_cmd + (tau_a - tau_cmd) (1 - e^(-dt/T)) T/dt: the same impulse as the lag's closed form, which
 * the built-in plant evaluates at every RK4 stage, held as the step's contract asks; xa[6..7] is tau_a. */
static int external_period(const uuv_campaign_plant *pl, double *xa, const double *tau, double t, double dt,
                           double inv_lag, double *x_next, double *thrust)
{
    double applied[2];
    if (inv_lag == 0.0) {
        applied[0] = tau[0];
        applied[1] = tau[1];
    } else {
        const double decay = exp(-dt * inv_lag), mean = (1.0 - decay) / (dt * inv_lag);
        for (int i = 0; i < 2; ++i) {
            applied[i] = tau[i] + (xa[6 + i] - tau[i]) * mean;
            xa[6 + i] = tau[i] + (xa[6 + i] - tau[i]) * decay;
        }
    }
    return pl->step(pl->ctx, t, dt, applied, x_next, thrust);
}

/* Period k on the run's plant: the built-in one (plant_period, the lines above) or in->plant. */
static int run_period(const uuv_campaign_in *in, const double *x, double *xa, const double *tau, const double *lam,
                      int k, double *x_next, double *thrust)
{
    if (in->plant != NULL) return external_period(in->plant, xa, tau, in->t[k], in->dt, in->inv_lag, x_next, thrust);
    const int rc = plant_period(x, xa, tau, lam, in->t + k, in->dt, in->p, in->inv_lag, x_next);
    thrust[0] = in->inv_lag == 0.0 ? tau[0] : xa[6];
    thrust[1] = in->inv_lag == 0.0 ? tau[1] : xa[7];
    return rc;
}

/* Noise drawn by the loop: the stream keys of what is drawn (lambda_1..3 first, then the
 * sensors with a standard deviation), their scales, and where each goes. */
typedef struct {
    uint64_t key[N_LAM + N_SENSORS];
    double std[N_LAM + N_SENSORS];
    int lam_drawn;           /* the first 3 streams are lambda_1..3 */
    int sensor[N_SENSORS];   /* stream of each drawn sensor in key[], in order */
    int m;                   /* streams drawn per step */
} run_streams;

static run_streams streams_of(const uuv_campaign_in *in)
{
    run_streams s;
    s.m = 0;
    s.lam_drawn = in->lam == NULL && in->lam_std != 0.0;
    if (s.lam_drawn)
        for (int i = 0; i < N_LAM; ++i) {
            s.key[s.m] = stream_key(in->lam_key, i);
            s.std[s.m++] = in->lam_std;
        }
    for (int i = 0; i < N_SENSORS; ++i) {
        s.sensor[i] = -1;
        if (in->noise == NULL && in->noise_std[i] != 0.0) {
            s.sensor[i] = s.m;
            s.key[s.m] = stream_key(in->noise_key, i);
            s.std[s.m++] = in->noise_std[i];
        }
    }
    return s;
}

/* Period k's disturbance noise and measurement y of state xm. */
static void step_noise(const uuv_campaign_in *in, const run_streams *s, int k, const double *xm, double *lam, double *y)
{
    double z[N_LAM + N_SENSORS];
    if (s->m > 0) campaign_normals(s->key, s->m, (uint64_t)k, z);
    for (int i = 0; i < N_LAM; ++i)
        lam[i] = in->lam != NULL ? in->lam[3 * k + i] : s->lam_drawn ? s->std[i] * z[i] : 0.0;
    for (int i = 0; i < N_SENSORS; ++i) {
        if (in->noise != NULL)
            y[i] = xm[i] + in->noise[6 * k + i];
        else if (s->sensor[i] >= 0)
            y[i] = xm[i] + s->std[s->sensor[i]] * z[s->sensor[i]];
        else
            y[i] = xm[i];
    }
}

/* The loop, once per precision: P is the API prefix, REAL its real type. The state history is
 * a ring of delay + 2 samples (enough for X[k - delay] and X[k + 1]), copied to out->X if given. */
#define MAX_RING 8
#define CAMPAIGN_LOOP(NAME, P, REAL)                                                                      \
    int NAME(const uuv_campaign_in *in, const uuv_campaign_out *out)                                     \
    {                                                                                                     \
        P##_state st;                                                                                     \
        P##_measurement m;                                                                                \
        P##_reference r;                                                                                  \
        P##_output o;                                                                                     \
        double xa[8] = {0, 0, 0, 0, 0, 0, 0, 0};                                                          \
        double ring[MAX_RING][6], acc[UUV_CAMPAIGN_N_METRICS];                                           \
        double *met = out->metrics != NULL ? out->metrics : acc;                                          \
        double tau[2], tau_prev[2] = {0.0, 0.0};                                                          \
        int approach = 1; /* ctl_init's mode */                                                          \
        const int depth = in->delay + 2;                                                                  \
        const REAL h = (REAL)in->dt;                                                                      \
        const run_streams s = streams_of(in);                                                             \
        int k;                                                                                            \
        if (in->delay < 0 || depth > MAX_RING) return -1;                                                 \
        for (int i = 0; i < 6; ++i) ring[0][i] = in->x0[i];                                               \
        if (out->X != NULL)                                                                               \
            for (int i = 0; i < 6; ++i) out->X[i] = in->x0[i];                                            \
        metrics_start(met);                                                                               \
        metrics_sample(met, in, 0, ring[0]);                                                              \
        if (in->plant != NULL && in->plant->reset(in->plant->ctx, in->x0, in->t[0], in->dt) != 0)         \
            return -1;                                                                                    \
        P##_ctl_init(&st);                                                                                \
        if (out->ctrl != NULL)                                                                            \
            for (int i = 0; i < N_CTRL; ++i) out->ctrl[i] = (double)st.ctrl[i];                           \
        for (k = 0; k < in->n; ++k) {                                                                     \
            const double *x = ring[k % depth];                                                            \
            const double *xm = ring[(k >= in->delay ? k - in->delay : 0) % depth];                        \
            double *x_next = ring[(k + 1) % depth];                                                       \
            const double *rk = in->ref + 6 * k;                                                           \
            double y[6], lam[3], thrust[2];                                                               \
            uint32_t status;                                                                              \
            step_noise(in, &s, k, xm, lam, y);                                                            \
            m.x = (REAL)y[0]; m.y = (REAL)y[1]; m.psi = (REAL)y[2];                                       \
            m.u = (REAL)y[3]; m.v = (REAL)y[4]; m.r = (REAL)y[5];                                         \
            r.xd = (REAL)rk[0]; r.yd = (REAL)rk[1]; r.xd_dot = (REAL)rk[2];                               \
            r.yd_dot = (REAL)rk[3]; r.xd_ddot = (REAL)rk[4]; r.yd_ddot = (REAL)rk[5];                     \
            status = P##_ctl_step(&st, &m, &r, h, &o);                                                    \
            tau[0] = (double)o.tau_u;                                                                     \
            tau[1] = (double)o.tau_r;                                                                     \
            if (run_period(in, x, xa, tau, lam, k, x_next, thrust) != 0) return -1;                       \
            if (!all_finite(x_next, 6)) break;                                                            \
            if (out->X != NULL)                                                                           \
                for (int i = 0; i < 6; ++i) out->X[6 * (k + 1) + i] = x_next[i];                          \
            if (out->tau != NULL) {                                                                       \
                out->tau[2 * k] = tau[0];                                                                 \
                out->tau[2 * k + 1] = tau[1];                                                             \
            }                                                                                             \
            if (out->ctrl != NULL)                                                                        \
                for (int i = 0; i < N_CTRL; ++i) out->ctrl[N_CTRL * (k + 1) + i] = (double)st.ctrl[i];    \
            if (out->status != NULL) out->status[k] = status;                                             \
            if (out->lam != NULL)                                                                         \
                for (int i = 0; i < 3; ++i) out->lam[3 * k + i] = lam[i];                                 \
            if (out->thrust != NULL) {                                                                    \
                out->thrust[2 * k] = thrust[0];                                                           \
                out->thrust[2 * k + 1] = thrust[1];                                                       \
            }                                                                                             \
            metrics_step(met, in, k, tau, tau_prev, status, &approach);                                   \
            metrics_sample(met, in, k + 1, x_next);                                                       \
            tau_prev[0] = tau[0];                                                                         \
            tau_prev[1] = tau[1];                                                                         \
        }                                                                                                 \
        metrics_end(met, in, k, ring[k % depth]);                                                         \
        return k;                                                                                         \
    }

CAMPAIGN_LOOP(uuv_campaign_loop, uuv_dsmc, double)
CAMPAIGN_LOOP(uuv_campaign_loop_f32, uuv_dsmc_f32, float)
