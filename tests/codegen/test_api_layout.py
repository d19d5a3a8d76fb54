"""The C API's sizes and wiring come from the step Function and symbolic.signals, not from the template.

A controller with one more state entry (what a mode or a delay buffer adds)
renders an API that declares, initialises, copies and checks six entries, and
compiles with its state-size assertion: nothing in the template counted five.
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
from symbolic.guards import STATUS_FLAGS
from symbolic.signals import CTRL, ETA, NU, REF
from tests.toolchains import require_tools

pytestmark = pytest.mark.codegen


def _step_status(name: str, n_ctrl: int) -> ca.Function:
    """A stand-in step_status(eta, nu, ctrl, ref, dt) -> (ctrl_next, tau, flags) with ``n_ctrl`` state entries."""
    eta, nu, ref = ca.SX.sym("eta", len(ETA)), ca.SX.sym("nu", len(NU)), ca.SX.sym("ref", len(REF))
    ctrl, dt = ca.SX.sym("ctrl", n_ctrl), ca.SX.sym("dt")
    nxt = ctrl + dt * (eta[0] - ref[0] + nu[1])
    flags = ca.vertcat(*[ca.if_else(nxt[0] > k, 1, 0) for k in range(len(STATUS_FLAGS))])
    return ca.Function(name, [eta, nu, ctrl, ref, dt], [nxt, nxt[0:2], flags],
                       ["eta", "nu", "ctrl", "ref", "dt"], ["ctrl_next", "tau", "flags"])  # fmt: skip


def test_layout_of_the_law():
    f = _step_status("s", len(CTRL))
    layout = api.step_layout(f)
    assert layout.args == ("in", "in + 3", "st->ctrl", "in + 6", "&dt")
    assert [s for s, _, _ in layout.gathered] == [*ETA, *NU, *REF]
    assert layout.outputs == (("ctrl_next", 5), ("tau", 2), ("flags", 4))
    assert layout.reals() == 12 + 5 + 2 + 4 + 2  # in, ctrl_next, tau, flags, dt and the sum (the former literal)


def test_a_function_that_does_not_match_the_signals_is_refused():
    with pytest.raises(ValueError, match="input ctrl has 6 elements, symbolic.signals.CTRL lists 5"):
        api.step_layout(_step_status("s", 6))


@pytest.mark.parametrize("p", PRECISIONS, ids=lambda p: p.name)
def test_a_larger_controller_state_renders_a_consistent_api(monkeypatch, tmp_path, p):
    require_tools("gcc")
    ctrl6 = (*CTRL, "mode")
    monkeypatch.setattr(api, "CTRL", ctrl6)
    monkeypatch.setattr(api, "_CTRL_UNITS", {**api._CTRL_UNITS, "mode": "1"})
    f = _step_status(p.symbol("step_status"), len(ctrl6))
    files = emit_c([f], Config(), CodegenOptions(name=p.prefix, casadi_real=p.real), "layout test")
    files.update(api.render_api(p, Config(), [f], files[p.source], files[p.header]))
    c, h = files[p.api_source], files[p.api_header]
    assert f"{p.prefix}_real ctrl[6];" in h and "F3_hat [N m], mode [1]" in h
    assert f"#define {p.PREFIX}_STATE_BYTES {8 * p.size + 8}" in h  # ctrl[6] + tau_last[2] reals, two uint32
    assert c.count("for (i = 0; i < 6; ++i)") == 2 and "FINITE(ctrl_next[5])" in c
    assert "ctrl_next[6], tau[2], flags[4]" in c
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    (tmp_path / STATUS_HEADER).write_text(status_header())
    # The API's own check: typedef char ..._state_bytes_check[sizeof(state) == STATE_BYTES ? 1 : -1].
    cmd = [find_compiler(), *strict_host_flags(), "-c", str(tmp_path / p.api_source), "-o", str(tmp_path / "api.o")]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
