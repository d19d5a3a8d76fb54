/*
 * ctl_only.c: the smallest program a user of the float32 API writes: init,
 * then ctl_step at a fixed rate. Linked with -Wl,--gc-sections and no C
 * library start-up, its map says what the controller costs in flash and
 * RAM, and its symbol table must hold no double-precision routine.
 * Inputs are volatile, so nothing is folded at compile time. Runs in QEMU
 * too: exits 0 when every step was accepted. Hand-written, not generated.
 */
#include <stdint.h>

#include "uuv_dsmc_f32_api.h"

volatile float pil_in[18] = {-15.0f, 90.0f, 0.3f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f,
                             0.0f,   0.0f,  0.0f, 100.0f, 1.0f, 0.0f, 0.0f, -0.01f, 0.01f};
volatile float pil_out[2];

int main(void) {
    uuv_dsmc_f32_state st;
    uint32_t k, errors = 0u;
    uuv_dsmc_f32_ctl_init(&st);
    for (k = 0u; k < 100u; ++k) {
        uuv_dsmc_f32_measurement m;
        uuv_dsmc_f32_reference r;
        uuv_dsmc_f32_output o;
        m.x = pil_in[0]; m.y = pil_in[1]; m.psi = pil_in[2];
        m.u = pil_in[3]; m.v = pil_in[4]; m.r = pil_in[5];
        r.xd = pil_in[11]; r.yd = pil_in[12]; r.xd_dot = pil_in[13];
        r.yd_dot = pil_in[14]; r.xd_ddot = pil_in[15]; r.yd_ddot = pil_in[16];
        if (uuv_dsmc_f32_ctl_step(&st, &m, &r, pil_in[17], &o) & UUV_DSMC_ERROR_MASK) ++errors;
        pil_out[0] = o.tau_u;
        pil_out[1] = o.tau_r;
    }
    return errors == 0u ? 0 : 1;
}
