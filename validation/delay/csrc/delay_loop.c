/*
 * delay_loop.c: the campaign's closed loop (validation/sim/csrc/campaign_loop.c) with the
 * delay-compensating controller of symbolic/predictor.py, for the phase-1 evidence of issue 23
 * until the campaign loop and the C API hold the predictor's history.
 *
 * Hand-written driver (not generated). It links
 *   - delay_ctl (emitted by validation/delay/loop.py with CasADi from symbolic.predictor's
 *     compensated_step): (eta[3], nu[3], ctrl[5], hist[3N], ref[6], dt) -> (ctrl_next[5],
 *     hist_next[3N], pred[6]), the controller step at the CasADi level (no C API: no input
 *     domain check, no held output on an error; a non-finite controller state ends the run);
 *   - uuv_plant_p_step and uuv_plant_lag_step of validation/sim/campaign_loop.py.
 * Timing as campaign_loop.c: at step k the controller reads X[k - delay] (X[0] before the
 * start) plus noise[k], returns tau[k] = ctrl_next[0:2], held on the plant (or on the actuator
 * lag's input) over [t[k], t[k] + dt] with the disturbance noise lam[k] of (45). The random
 * numbers come in as arrays (the campaign loop's own generator, drawn by the caller).
 * Returns the completed steps (n, or the step whose controller or plant state was not
 * finite), -1 on a generated function's error or a bad argument.
 */
#include <math.h>
#include <stddef.h>

#include "delay_ctl.h"
#include "uuv_campaign_plant.h"

#define WORK(n) ((n) > 0 ? (n) : 1)
#define MAX_DELAY 16
#define MAX_HIST (3 * 16)

static int finite(const double *a, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(a[i])) return 0;
    return 1;
}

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

/* ref [(n+1)*6], t [n+1], lam [n*3], noise [(n+1)*6] or NULL, x0 [6], p [16]; X [(n+1)*6], tau [n*2],
 * pred [n*6] (the controller's prediction of X[k], or NULL), hist0 [3N] or NULL (zeros: ctl_init). */
int delay_loop(int n, double dt, int delay, int n_hist, double inv_lag, const double *t, const double *ref,
               const double *p, const double *x0, const double *lam, const double *noise, const double *hist0,
               double *X, double *tau, double *pred)
{
    const casadi_real *arg[WORK(delay_ctl_SZ_ARG)];
    casadi_real *res[WORK(delay_ctl_SZ_RES)];
    casadi_int iw[WORK(delay_ctl_SZ_IW)];
    casadi_real w[WORK(delay_ctl_SZ_W)];
    double ring[MAX_DELAY + 2][6], ctrl[5] = {0, 0, 0, 0, 0}, ctrl_next[5], xa[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    double hist[MAX_HIST + 1], hist_next[MAX_HIST + 1], pk[6];
    const int depth = delay + 2;
    int k;
    if (delay < 0 || delay > MAX_DELAY || n_hist < 0 || n_hist > MAX_HIST || n_hist != delay_ctl_sparsity_in(3)[0])
        return -1;
    for (int i = 0; i < n_hist; ++i) hist[i] = hist0 != NULL ? hist0[i] : 0.0;
    for (int i = 0; i < 6; ++i) ring[0][i] = X[i] = x0[i];
    for (k = 0; k < n; ++k) {
        const double *x = ring[k % depth];
        const double *xm = ring[(k >= delay ? k - delay : 0) % depth];
        double *x_next = ring[(k + 1) % depth];
        double y[6];
        for (int i = 0; i < 6; ++i) y[i] = xm[i] + (noise != NULL ? noise[6 * k + i] : 0.0);
        arg[0] = y; arg[1] = y + 3; arg[2] = ctrl; arg[3] = hist; arg[4] = ref + 6 * k; arg[5] = &dt;
        res[0] = ctrl_next; res[1] = hist_next; res[2] = pk;
        if (delay_ctl(arg, res, iw, w, 0) != 0) return -1;
        if (!finite(ctrl_next, 5) || !finite(hist_next, n_hist)) break;
        tau[2 * k] = ctrl_next[0];
        tau[2 * k + 1] = ctrl_next[1];
        if (pred != NULL)
            for (int i = 0; i < 6; ++i) pred[6 * k + i] = pk[i];
        if (plant_period(x, xa, tau + 2 * k, lam + 3 * k, t + k, dt, p, inv_lag, x_next) != 0) return -1;
        if (!finite(x_next, 6)) break;
        for (int i = 0; i < 6; ++i) X[6 * (k + 1) + i] = x_next[i];
        for (int i = 0; i < 5; ++i) ctrl[i] = ctrl_next[i];
        for (int i = 0; i < n_hist; ++i) hist[i] = hist_next[i];
    }
    return k;
}
