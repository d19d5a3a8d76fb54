/*
 * campaign_loop.c: the closed loop of closed_loop.c with what a robustness
 * campaign varies, one call per run.
 *
 * Hand-written driver (not generated). It links
 *   - the C API of the controller, uuv_dsmc_ctl_step (double) and
 *     uuv_dsmc_f32_ctl_step (float32), as firmware calls it, so every
 *     status bit the API raises is returned per step;
 *   - uuv_plant_p_step and uuv_plant_lag_step, model (1) over one control
 *     period with the plant's coefficients as a run-time vector p (emitted by
 *     validation/sim/campaign_loop.py from symbolic/model.py), the second
 *     behind a first-order actuator lag.
 * Timing as closed_loop.c: at sample k the controller reads the measurement
 * of X[k - delay] (X[0] before the start) plus noise[k], returns tau[k], held
 * on the plant (or on the actuator lag's input) over [t[k], t[k] + dt].
 * With noise NULL, delay 0, inv_lag 0 and the double API this is exactly the
 * loop of closed_loop.c (a test checks the trajectories bit for bit).
 *
 * Arrays are row-major, caller-owned: t[n+1], ref[(n+1)*6], lam[n*3],
 * noise[(n+1)*6] or NULL, p[14], X[(n+1)*6] (X[0..5] set on entry),
 * tau[n*2] (controller outputs), ctrl[(n+1)*5] or NULL (controller state,
 * ctrl[0] = the API's initial state), status[n]. The controller starts from
 * ctl_init (zero state), the actuator at rest (tau_a = 0). Returns the
 * number of completed steps: n, or the k at which the plant's step k produced
 * a non-finite state; -1 if a generated plant function reports an error.
 * A controller error (an API error bit) is not a stop: the API then holds
 * its last valid output, as on the vehicle, and the bit is in status[k].
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "uuv_dsmc_api.h"
#include "uuv_dsmc_f32_api.h"
#include "uuv_campaign_plant.h"

#define WORK(n) ((n) > 0 ? (n) : 1)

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

/* The loop, once per precision: P is the API prefix, REAL its real type. */
#define CAMPAIGN_LOOP(NAME, P, REAL)                                                                      \
    int NAME(int n, double dt, const double *t, const double *ref, const double *lam,                    \
             const double *noise, int delay, const double *p, double inv_lag, double *X, double *tau,     \
             double *ctrl, uint32_t *status)                                                              \
    {                                                                                                     \
        P##_state st;                                                                                     \
        P##_measurement m;                                                                                \
        P##_reference r;                                                                                  \
        P##_output o;                                                                                     \
        double xa[8] = {0, 0, 0, 0, 0, 0, 0, 0};                                                          \
        const REAL h = (REAL)dt;                                                                          \
        P##_ctl_init(&st);                                                                                \
        if (ctrl != NULL)                                                                                 \
            for (int i = 0; i < 5; ++i) ctrl[i] = (double)st.ctrl[i];                                     \
        for (int k = 0; k < n; ++k) {                                                                     \
            const double *xm = X + 6 * (k >= delay ? k - delay : 0);                                      \
            const double *rk = ref + 6 * k;                                                               \
            double y[6];                                                                                  \
            for (int i = 0; i < 6; ++i) y[i] = noise != NULL ? xm[i] + noise[6 * k + i] : xm[i];         \
            m.x = (REAL)y[0]; m.y = (REAL)y[1]; m.psi = (REAL)y[2];                                       \
            m.u = (REAL)y[3]; m.v = (REAL)y[4]; m.r = (REAL)y[5];                                         \
            r.xd = (REAL)rk[0]; r.yd = (REAL)rk[1]; r.xd_dot = (REAL)rk[2];                               \
            r.yd_dot = (REAL)rk[3]; r.xd_ddot = (REAL)rk[4]; r.yd_ddot = (REAL)rk[5];                     \
            status[k] = P##_ctl_step(&st, &m, &r, h, &o);                                                 \
            tau[2 * k] = (double)o.tau_u;                                                                 \
            tau[2 * k + 1] = (double)o.tau_r;                                                             \
            if (ctrl != NULL)                                                                             \
                for (int i = 0; i < 5; ++i) ctrl[5 * (k + 1) + i] = (double)st.ctrl[i];                   \
            if (plant_period(X + 6 * k, xa, tau + 2 * k, lam + 3 * k, t + k, dt, p, inv_lag,             \
                             X + 6 * (k + 1)) != 0)                                                       \
                return -1;                                                                                \
            if (!all_finite(X + 6 * (k + 1), 6)) return k;                                                \
        }                                                                                                 \
        return n;                                                                                         \
    }

CAMPAIGN_LOOP(uuv_campaign_loop, uuv_dsmc, double)
CAMPAIGN_LOOP(uuv_campaign_loop_f32, uuv_dsmc_f32, float)
