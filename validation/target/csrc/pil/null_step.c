/* null_step.c: stand-ins with the controller's signatures, the baseline of
 * harness.c's timing loops (their own file, so no call is optimised away). */
#include <stdint.h>

#include "pil_precision.h"

uint32_t NULL_CTL(P(state) *st, const P(measurement) *m, const P(reference) *r, P(real) dt, P(output) *o);
int NULL_STEP(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem);

uint32_t NULL_CTL(P(state) *st, const P(measurement) *m, const P(reference) *r, P(real) dt, P(output) *o) {
    (void)st; (void)m; (void)r; (void)dt; (void)o;
    return 0u;
}

int NULL_STEP(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem) {
    (void)arg; (void)res; (void)iw; (void)w; (void)mem;
    return 0;
}
