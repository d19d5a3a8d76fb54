/*
 * shim_step.inc: uuv_dsmc[_f32]_ctl_init / _ctl_step / _fwd_stats over the candidate's emitted step.
 * Included once per precision by a two-line wrapper (harness.py writes it) that defines
 * P (API prefix), REAL, FN (the CasADi function) and includes FN's header.
 *
 * As the exported API: tau = ctrl_next[0:2] is applied until the next step; a non-finite result
 * leaves the state unchanged and outputs the last valid tau with ERR_NUMERIC. The domain checks
 * of the exported API are left out (the campaign's runs stay inside it).
 */
#include <math.h>
#include <string.h>

#include "shim_api.h"

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define PF(name) CAT(P, name)
#define FNX(name) CAT(FN, name)
#define WORK(n) ((n) > 0 ? (n) : 1)

static double stats[FWD_N_STATS];

void PF(_ctl_init)(PF(_state) *st)
{
    memset(st, 0, sizeof *st);
    stats[0] = stats[1] = 0.0;
    stats[2] = 0.0;
    stats[3] = stats[4] = -1.0;
}

void PF(_fwd_stats)(double *out)
{
    for (int i = 0; i < FWD_N_STATS; ++i) out[i] = stats[i];
}

uint32_t PF(_ctl_step)(PF(_state) *st, const PF(_measurement) *m, const PF(_reference) *r, REAL dt, PF(_output) *o)
{
    const REAL eta[3] = {m->x, m->y, m->psi};
    const REAL nu[3] = {m->u, m->v, m->r};
    const REAL ref[6] = {r->xd, r->yd, r->xd_dot, r->yd_dot, r->xd_ddot, r->yd_ddot};
    REAL next[FWD_NX], tau[2], flags[FWD_NF];
    const REAL *arg[WORK(FNX(_SZ_ARG))];
    REAL *res[WORK(FNX(_SZ_RES))];
    int iw[WORK(FNX(_SZ_IW))];
    REAL w[WORK(FNX(_SZ_W))];
    uint32_t status = 0;
    int ok = 1;
    arg[0] = eta; arg[1] = nu; arg[2] = st->ctrl; arg[3] = ref; arg[4] = &dt;
    res[0] = next; res[1] = tau; res[2] = flags;
    if (FN(arg, res, iw, w, 0) != 0) ok = 0;
    for (int i = 0; i < FWD_NX; ++i) ok = ok && isfinite(next[i]);
    if (!ok) {
        o->tau_u = st->tau_last[0];
        o->tau_r = st->tau_last[1];
        o->status = UUV_DSMC_ERR_NUMERIC;
        return o->status;
    }
#if FWD_MODE >= 0
    {
        const int was = st->ctrl[FWD_MODE] >= 0.5, now = next[FWD_MODE] >= 0.5;
        const double k = (double)st->steps;
        if (was != now) {
            stats[0] += 1.0;
            stats[3] = k;
        }
        if (!now) stats[1] += 1.0;
        if (now && stats[4] < 0.0) stats[4] = k;
        stats[2] = now;
    }
#endif
    memcpy(st->ctrl, next, sizeof next);
    st->tau_last[0] = tau[0];
    st->tau_last[1] = tau[1];
    /* flags in symbolic.guards.status_flag_names order: singular_guard, yaw_gain_low, reverse,
     * saturated[, approach] -> bits 2, 3, 4, 5[, 6] */
    for (int i = 0; i < FWD_NF; ++i)
        if (flags[i] != 0) status |= 1u << (2 + i);
    st->steps += 1;
    st->status = status;
    o->tau_u = tau[0];
    o->tau_r = tau[1];
    o->status = status;
    return status;
}
