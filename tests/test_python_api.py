"""The public Python API (validation.controller, docs/python_api.md): the C API's numbers, status names, the cache,
any configuration, one clear error per bad argument, and the page's worked example run as written."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

import validation.host.api as host_api
from codegen.precision import NAMES, by_name
from symbolic.config import Config, ConfigError
from symbolic.signals import controller_state
from validation.controller import MEASUREMENT, REFERENCE, BuildError, Controller, default_cache_dir
from validation.host.api import STATUS, CompiledApi
from validation.host.sampling import random_inputs

pytestmark = pytest.mark.sil

ROOT = Path(__file__).resolve().parent.parent
MEAS = (1.0, 2.0, 0.3, 1.0, 0.1, 0.05)
REF = (0.0, 0.0, 1.0, 0.2, 0.01, 0.02)


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("controller_cache")


@pytest.fixture(scope="module", params=NAMES)
def ctl(cache, request) -> Controller:
    return Controller.build(precision=request.param, cache_dir=cache)


def _names(bits: int) -> tuple[str, ...]:
    """The bits' names from validation.host.api.STATUS (the header's table), in bit order."""
    return tuple(n for n, v in sorted(STATUS.items(), key=lambda kv: kv[1]) if bits & v)


def test_steps_are_the_c_api_bit_for_bit(ctl):
    # The same library through the internal layer, fed the same inputs: every tau, status word and state equal
    # exactly (one ctl_step each; the wrapper only converts), sequences and mappings alike.
    ref_api = CompiledApi(ctl.library, by_name(ctl.precision), ctl.config)
    ctl.reset()
    x = random_inputs(200, np.random.default_rng(25))
    for i in range(len(x)):
        eta, nu, _, ref, dt = x.row(i)
        meas = dict(zip(MEASUREMENT, [*eta, *nu])) if i % 2 else np.concatenate([eta, nu])
        refs = dict(zip(REFERENCE, ref)) if i % 3 == 0 else list(ref)
        tau, status = ctl.step(meas, refs, float(dt[0]))
        want = ref_api.step(eta, nu, ref, float(dt[0]))
        assert (tau.tau_u, tau.tau_r) == tuple(want.tau) and all(type(t) is float for t in tau)
        assert status.bits == want.status and status.names == _names(want.status)
        assert list(ctl.state.values()) == list(ref_api.ctrl) and ctl.steps == ref_api.state.steps == i + 1
    assert ctl.steps == 200 and list(ctl.state) == list(controller_state(Config()))


def test_an_out_of_domain_input_is_err_input_and_holds_everything(ctl):
    ctl.reset()
    tau, status = ctl.step(MEAS, REF, 0.01)
    assert status.names == () and not status.error and tau.tau_u != 0.0
    state = ctl.state
    for meas, ref, dt in [
        ((*MEAS[:2], math.nan, *MEAS[3:]), REF, 0.01),  # NaN heading
        (MEAS, (1e9, *REF[1:]), 0.01),  # reference beyond POS_MAX
        (MEAS, REF, 0.0),
        (MEAS, REF, 2.0),
    ]:  # dt outside (0, dt_max = 1 s]
        held, bad = ctl.step(meas, ref, dt)
        assert bad.names == ("ERR_INPUT",) and bad.bits == STATUS["ERR_INPUT"] and bad.error
        assert held == tau and ctl.state == state and ctl.steps == 1
    ctl.reset()
    assert ctl.steps == 0 and set(ctl.state.values()) == {0.0}


def test_a_saturating_step_names_its_bit(ctl):
    # 50 m behind a 1 m/s reference, going astern at 10 m/s, one step of 1 s: the surge rate T1 takes tau_u past
    # tau_u_max (2000 N) at once, where the clamp holds it.
    ctl.reset()
    tau, status = ctl.step((-50.0, 0.0, 0.0, -10.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0, 0.0, 0.0), 1.0)
    assert status.names == ("SATURATED",) and not status.error
    assert tau.tau_u == ctl.state["tau_u"] == Config().options.tau_u_max


def test_a_second_build_is_a_cache_hit(cache, monkeypatch):
    first = Controller.build(cache_dir=cache)
    stamp = first.library.stat().st_mtime_ns
    folders = sorted(cache.iterdir())

    def no_compile(*args, **kwargs):
        raise AssertionError("compiled again: the cache missed")

    monkeypatch.setattr(host_api, "build_shared", no_compile)
    for precision in NAMES:  # one library holds both precisions
        again = Controller.build(precision=precision, cache_dir=str(cache))
        assert again.library == first.library and again.library.stat().st_mtime_ns == stamp
    assert sorted(cache.iterdir()) == folders and first.library.parent.name.startswith("controller-")


def test_the_default_cache_is_the_users(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "uuv-dsmc" / "controller"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == Path.home() / ".cache" / "uuv-dsmc" / "controller"


@pytest.mark.parametrize("precision", NAMES)
def test_an_exported_configuration_with_forward_and_a_delay(cache, precision):
    # Forward tracking starts in its approach mode (APPROACH from the first step, the state's tracking 0);
    # delay_steps = 1 adds one stored period, which the step fills with the tau it returns and the dt it got.
    cfg = Config().with_options(forward=True, delay_steps=1)
    ctl = Controller.build(cfg, precision, cache)
    assert ctl.config == cfg and list(ctl.state) == list(controller_state(cfg))
    tau, status = ctl.step((-20.0, 5.0, 1.0, 0.0, 0.0, 0.0), REF, 0.05)
    assert status.names == ("APPROACH",) and ctl.state["tracking"] == 0.0
    dt_stored = float(np.float32(0.05)) if precision == "float32" else 0.05  # the C's real
    assert (ctl.state["hist0_tau_u"], ctl.state["hist0_tau_r"], ctl.state["hist0_dt"]) == (*tau, dt_stored)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(precision="f64"), "precision: one of 'double', 'float32', got 'f64'"),
        (dict(config=3), "config: a symbolic.config.Config, the path of a TOML configuration or None, got int"),
        (dict(config="nope.toml"), "config: configuration file nope.toml does not exist"),
        (dict(config=Path(__file__)), f"config: configuration file {Path(__file__)} is not valid TOML"),
    ],
)
def test_a_bad_build_argument_is_one_clear_error(cache, kwargs, message):
    with pytest.raises(ValueError) as err:
        Controller.build(cache_dir=cache, **kwargs)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)
    assert isinstance(err.value, ConfigError) == ("config" in kwargs and kwargs["config"] != 3)


@pytest.mark.parametrize(
    "args, message",
    [
        ((MEAS[:5], REF, 0.01), "measurement: 6 numbers (x, y, psi, u, v, r), got 5 values"),
        ((dict(x=1.0, y=2.0), REF, 0.01), "measurement: missing psi, u, v, r (a mapping needs exactly"),
        ((dict(zip(MEASUREMENT, MEAS), z=0.0), REF, 0.01), "measurement: unknown z (a mapping needs exactly"),
        (
            ("x y psi", REF, 0.01),
            "measurement: 6 numbers (x, y, psi, u, v, r) as a sequence or a mapping by name, got str",
        ),
        (((*MEAS[:5], None), REF, 0.01), "measurement: r must be a real number, got None"),
        ((MEAS, REF + (0.0,), 0.01), "reference: 6 numbers (xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot), got 7 values"),
        ((MEAS, 5.0, 0.01), "reference: 6 numbers (xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot) as a sequence"),
        ((MEAS, REF, "fast"), "dt: must be a real number [s], got 'fast'"),
    ],
)
def test_a_bad_step_argument_is_one_clear_error_and_no_step(ctl, args, message):
    ctl.reset()
    with pytest.raises(ValueError) as err:
        ctl.step(*args)
    assert str(err.value).startswith(message), str(err.value)
    assert ctl.steps == 0


@pytest.mark.closedloop
def test_the_worked_example_runs_as_written(monkeypatch, tmp_path, capsys):
    """docs/python_api.md's example (its second python block), exec'd unchanged with the cache in a tmp folder."""
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "python_api.md").read_text(), re.S)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.chdir(ROOT)
    ns: dict = {}
    exec(compile(blocks[1], "docs/python_api.md", "exec"), ns)
    # docs/plants.md: validation.reproduce reports 0.016 m (e RMS over the last quarter of the circle) for this
    # vehicle, start and current, through the plant FMU in the compiled loop at dt = 0.01 s. The example's loop is
    # independent of that one (Python plant, 0.05 s period); 0.03 m allows for the longer period, and is far below
    # what a miswired loop leaves (the start's 18 m, or a limit cycle of decimetres).
    assert ns["e_rms"] < 0.03
    assert 0 < ns["saturated"] < ns["n"] // 10  # the approach saturates, the tracking does not
    assert re.fullmatch(
        r"e RMS over the last quarter 0\.0\d+ m; saturated \d+ of 12000 steps; F1_hat -?\d+\.\d N\n",
        capsys.readouterr().out,
    )
    assert os.listdir(tmp_path / "uuv-dsmc" / "controller")  # built into the user's cache, here the tmp one


def test_no_compiler_is_a_build_error_that_says_so(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(BuildError, match=r"^no C compiler found \(tried /nonexistent/cc\)"):
        Controller.build(cache_dir=tmp_path)
    assert not list(tmp_path.iterdir())  # nothing half-built left in the cache


def test_a_config_in_matrix_terms_warns_what_model_1_neglects(cache, tmp_path):
    """A TOML configuration given as M and D matrices builds, with one UserWarning per off-diagonal term that
    model (1) leaves out (the commands print the same lines as ``warning:``)."""
    import warnings

    from tests.symbolic.test_config import MATRICES_TOML

    p = tmp_path / "md.toml"
    p.write_text(MATRICES_TOML)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ctl = Controller.build(p, cache_dir=cache)
    neglected = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert len(neglected) == 4 and all(m.startswith(f"config {p}: vehicle.") for m in neglected), neglected
    assert all(w.filename == __file__ for w in caught), "the warning points at the caller's line"
    assert ctl.config.vehicle.m22 == 270.0  # the diagonal is used
