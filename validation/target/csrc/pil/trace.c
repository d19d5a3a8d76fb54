/*
 * trace.c: the float32 ctl_step once per input row, from a single call site, for the
 * instruction trace of validation/target/trace.py (QEMU -singlestep -d exec,nochain;
 * the executed addresses between the entry of uuv_dsmc_f32_ctl_step and the return
 * to this call site are one call). Rows come from pil_inputs.c (float32 bit
 * patterns, eta nu ctrl[PIL_N_CTRL] ref dt); the state is set per row as harness.c does:
 * ctl_init, then ctrl = the row's. No printf: the log holds the controller alone.
 * Hand-written, not generated.
 */
#include <stdint.h>
#include <string.h>

#include "pil_inputs.h"
#include "uuv_dsmc_f32_api.h"

volatile float trace_sink;
volatile uint32_t trace_status;

int main(void) {
    uint32_t i;
    int k;
    for (i = 0u; i < PIL_N; ++i) {
        float v[PIL_WORDS];
        uuv_dsmc_f32_measurement m;
        uuv_dsmc_f32_reference r;
        uuv_dsmc_f32_state st;
        uuv_dsmc_f32_output o;
        memcpy(v, pil_in[i], sizeof v);
        m.x = v[0]; m.y = v[1]; m.psi = v[2];
        m.u = v[3]; m.v = v[4]; m.r = v[5];
        r.xd = v[PIL_REF]; r.yd = v[PIL_REF + 1]; r.xd_dot = v[PIL_REF + 2];
        r.yd_dot = v[PIL_REF + 3]; r.xd_ddot = v[PIL_REF + 4]; r.yd_ddot = v[PIL_REF + 5];
        uuv_dsmc_f32_ctl_init(&st);
        for (k = 0; k < PIL_N_CTRL; ++k) st.ctrl[k] = v[PIL_CTRL + k];
        st.tau_last[0] = v[PIL_CTRL];
        st.tau_last[1] = v[PIL_CTRL + 1];
        trace_status = uuv_dsmc_f32_ctl_step(&st, &m, &r, v[PIL_DT], &o);
        trace_sink = o.tau_u + o.tau_r;
    }
    return 0;
}
