/*
 * closed_loop.c: the closed loop of the paper's section 4 in C, one call per run.
 *
 * Hand-written driver (not generated). It links
 *   - uuv_dsmc_step, the controller exactly as emitted into generated/, and
 *   - uuv_plant_step, one control period of model (1) (RK4, input held),
 *     emitted at run time by validation/sim/closed_loop.py from symbolic/model.py
 *     with the plant's parameters baked in (never written into generated/).
 * Timing, as validation/sim/simulate.py documents: at sample k the controller
 * reads X[k], ctrl[k], ref[k] and returns ctrl[k+1] and tau[k]; tau[k] and
 * the noise lam[k] are held on the plant over [t[k], t[k] + dt]. The
 * controller reads the positions as the C API passes them, with the reference
 * point as origin ((x - xd, y - yd) and (0, 0)): the law reads only x - xd, so
 * for it the results are bit for bit those of the absolute positions, and a
 * delay compensation's prediction (added to the position) rounds as the API's.
 *
 * Arrays are row-major, caller-owned: t[n+1], ref[(n+1)*6], lam[n*3],
 * X[(n+1)*6] (X[0..5] set on entry), ctrl[(n+1)*N] (ctrl[0..N-1] set on entry;
 * N = uuv_closed_loop_n_ctrl(), the whole controller state), tau[n*2]. Returns the number of completed steps: n, or the k at which
 * step k (controller or plant) produced a non-finite number; -1 if a
 * generated function reports an error.
 */
#include <math.h>

#include "uuv_dsmc.h"
#include "uuv_plant.h"

/* C99 forbids zero-length arrays; the generated work sizes may be 0. */
#define WORK(n) ((n) > 0 ? (n) : 1)

static int all_finite(const double *a, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(a[i])) return 0;
    return 1;
}

/* Entries of the controller state the step reads: its input 2 (ctrl), a dense column. */
int uuv_closed_loop_n_ctrl(void) { return (int)uuv_dsmc_step_sparsity_in(2)[0]; }

int uuv_closed_loop(int n, double dt, const double *t, const double *ref, const double *lam,
                    double *X, double *ctrl, double *tau)
{
    const int nc = uuv_closed_loop_n_ctrl();
    const casadi_real *c_arg[WORK(uuv_dsmc_step_SZ_ARG)];
    casadi_real *c_res[WORK(uuv_dsmc_step_SZ_RES)];
    casadi_int c_iw[WORK(uuv_dsmc_step_SZ_IW)];
    casadi_real c_w[WORK(uuv_dsmc_step_SZ_W)];
    const casadi_real *p_arg[WORK(uuv_plant_step_SZ_ARG)];
    casadi_real *p_res[WORK(uuv_plant_step_SZ_RES)];
    casadi_int p_iw[WORK(uuv_plant_step_SZ_IW)];
    casadi_real p_w[WORK(uuv_plant_step_SZ_W)];

    for (int k = 0; k < n; ++k) {
        double *x = X + 6 * k;
        const double *rk = ref + 6 * k;
        const double eta[3] = {x[0] - rk[0], x[1] - rk[1], x[2]}; /* the reference point as origin */
        const double r0[6] = {0.0, 0.0, rk[2], rk[3], rk[4], rk[5]};
        c_arg[0] = eta;            /* eta = (x, y, psi) */
        c_arg[1] = x + 3;          /* nu = (u, v, r) */
        c_arg[2] = ctrl + nc * k;
        c_arg[3] = r0;
        c_arg[4] = &dt;
        c_res[0] = ctrl + nc * (k + 1);
        c_res[1] = tau + 2 * k;
        if (uuv_dsmc_step(c_arg, c_res, c_iw, c_w, 0) != 0) return -1;
        if (!all_finite(ctrl + nc * (k + 1), nc)) return k;

        p_arg[0] = x;
        p_arg[1] = tau + 2 * k;
        p_arg[2] = lam + 3 * k;
        p_arg[3] = t + k;
        p_arg[4] = &dt;
        p_res[0] = X + 6 * (k + 1);
        if (uuv_plant_step(p_arg, p_res, p_iw, p_w, 0) != 0) return -1;
        if (!all_finite(X + 6 * (k + 1), 6)) return k;
    }
    return n;
}
