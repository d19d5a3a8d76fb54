/*
 * shim_api.h: the C API campaign_loop.c calls (uuv_dsmc_ctl_step, uuv_dsmc_f32_ctl_step), over a
 * candidate controller of docs/forward.md instead of the exported one.
 *
 * Experiment harness, hand-written (validation/forward/harness.py builds it). The loop of
 * validation/sim/csrc/campaign_loop.c is compiled unchanged against these declarations, so the
 * noise, delay, lag, plant and metrics of a run are exactly the campaign's; only the controller
 * differs. A candidate is a CasADi Function step(eta[3], nu[3], ctrl[FWD_NX], ref[6], dt) ->
 * (ctrl_next[FWD_NX], tau[2], flags[FWD_NF]) emitted for double and for float (FWD_NX, FWD_NF,
 * FWD_MODE: -D flags; FWD_MODE is the index of the supervisor's mode in ctrl, -1 for none).
 */
#ifndef FWD_SHIM_API_H
#define FWD_SHIM_API_H

#include <stdint.h>

#include "uuv_dsmc_status.h"

#define UUV_DSMC_APPROACH (1u << 6) /* the forward supervisor is in its approach mode */

/* Per-run counters of the mode, reset by ctl_init: switches, steps in approach, the last mode,
 * the step of the last switch (-1: none) and of the first step in track (-1: never). */
#define FWD_N_STATS 5

#define FWD_DECLARE(P, REAL)                                                                          \
    typedef struct { REAL x, y, psi, u, v, r; } P##_measurement;                                      \
    typedef struct { REAL xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot; } P##_reference;                   \
    typedef struct { REAL tau_u, tau_r; uint32_t status; } P##_output;                                \
    typedef struct { REAL ctrl[FWD_NX]; REAL tau_last[2]; uint32_t steps, status; } P##_state;        \
    void P##_ctl_init(P##_state *st);                                                                 \
    uint32_t P##_ctl_step(P##_state *st, const P##_measurement *m, const P##_reference *r, REAL dt,   \
                          P##_output *o);                                                             \
    void P##_fwd_stats(double *out);

FWD_DECLARE(uuv_dsmc, double)
FWD_DECLARE(uuv_dsmc_f32, float)

#endif
