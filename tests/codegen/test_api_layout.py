"""The C API's sizes and wiring come from the step Function and symbolic.signals, not from the template.

A controller with more state entries (what the forward mode and the delay
history add) renders an API that declares, initialises, copies and checks
them all, and compiles with its state-size assertion: nothing in the template
counts five.
"""

from __future__ import annotations

import subprocess

import casadi as ca
import pytest

import codegen.api as api
from codegen.compiler import find_compiler, strict_host_flags
from codegen.emit import CodegenOptions, emit_c
from codegen.precision import PRECISIONS, STATUS_HEADER
from codegen.status import status_header
from symbolic.config import Config
from symbolic.guards import STATUS_FLAGS, status_flag_names
from symbolic.signals import CTRL, ETA, NU, REF, controller_state
from tests.toolchains import require_tools

pytestmark = pytest.mark.codegen


def _step_status(name: str, n_ctrl: int, n_flags: int = len(STATUS_FLAGS)) -> ca.Function:
    """A stand-in step_status(eta, nu, ctrl, ref, dt) -> (ctrl_next, tau, flags) with ``n_ctrl`` state entries."""
    eta, nu, ref = ca.SX.sym("eta", len(ETA)), ca.SX.sym("nu", len(NU)), ca.SX.sym("ref", len(REF))
    ctrl, dt = ca.SX.sym("ctrl", n_ctrl), ca.SX.sym("dt")
    nxt = ctrl + dt * (eta[0] - ref[0] + nu[1])
    flags = ca.vertcat(*[ca.if_else(nxt[0] > k, 1, 0) for k in range(n_flags)])
    return ca.Function(
        name,
        [eta, nu, ctrl, ref, dt],
        [nxt, nxt[0:2], flags],
        ["eta", "nu", "ctrl", "ref", "dt"],
        ["ctrl_next", "tau", "flags"],
    )


def test_layout_of_the_law():
    f = _step_status("s", len(CTRL))
    layout = api.step_layout(f)
    assert layout.args == ("in", "in + 3", "st->ctrl", "in + 6", "&dt")
    assert [s for s, _, _ in layout.gathered] == [*ETA, *NU, *REF]
    assert layout.outputs == (("ctrl_next", 5), ("tau", 2), ("flags", 4))
    assert layout.reals() == 12 + 5 + 2 + 4 + 2  # in, ctrl_next, tau, flags, dt and the sum (the former literal)


def test_a_function_that_does_not_match_the_signals_is_refused():
    with pytest.raises(ValueError, match="input ctrl has 6 elements, symbolic.signals.controller_state lists 5"):
        api.step_layout(_step_status("s", 6))
    # the configuration's state decides: forward adds three entries, the flags one more
    with pytest.raises(ValueError, match="input ctrl has 6 elements, symbolic.signals.controller_state lists 8"):
        api.step_layout(_step_status("s", 6), Config().with_options(forward=True))


@pytest.mark.parametrize("p", PRECISIONS, ids=lambda p: p.name)
def test_a_larger_controller_state_renders_a_consistent_api(tmp_path, p):
    # delay_steps = 1 and forward: 5 + 3 + 3 = 11 entries, 5 flags; a stand-in step of that shape renders an
    # API that declares, initialises, copies and checks eleven entries and compiles with its size assertion.
    require_tools("gcc")
    cfg = Config().with_options(forward=True, delay_steps=1)
    n = len(controller_state(cfg))
    assert n == 11
    f = _step_status(p.symbol("step_status"), n, len(status_flag_names(cfg.options)))
    files = emit_c([f], cfg, CodegenOptions(name=p.prefix, casadi_real=p.real), "layout test")
    files.update(api.render_api(p, cfg, [f], files[p.source], files[p.header]))
    c, h = files[p.api_source], files[p.api_header]
    assert f"{p.prefix}_real ctrl[11];" in h and "F3_hat [N m], then [5..10] as listed above" in h
    assert f"#define {p.PREFIX}_STATE_BYTES {13 * p.size + 8}" in h  # ctrl[11] + tau_last[2] reals, two uint32
    assert f"#define {p.PREFIX}_STATE_TRACKING 5" in h and f"#define {p.PREFIX}_STATE_HIST 8" in h
    assert "[8] hist0_tau_u [N]" in h and "[10] hist0_dt [s]" in h
    assert c.count("for (i = 0; i < 11; ++i)") == 2 and "FINITE(ctrl_next[10])" in c
    assert "ctrl_next[11], tau[2], flags[5]" in c and "status |= UUV_DSMC_APPROACH;" in c
    assert "record_period(st, dt)" in c and c.count("return fail(st, dt, out, ") == 4
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    (tmp_path / STATUS_HEADER).write_text(status_header(cfg.options))
    # The API's own check: typedef char ..._state_bytes_check[sizeof(state) == STATE_BYTES ? 1 : -1].
    cmd = [find_compiler(), *strict_host_flags(), "-c", str(tmp_path / p.api_source), "-o", str(tmp_path / "api.o")]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
