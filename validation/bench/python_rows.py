"""The Python rows: what a Python user would otherwise do (numpy, the CasADi Function), per call and vectorised."""

from __future__ import annotations

import importlib.util
import time
from typing import Callable

import casadi as ca
import numpy as np

from symbolic import guards
from symbolic.backend import NUMPY
from symbolic.config import Config

from validation.host.sampling import random_inputs
from .report import Row, timing_row
from .sizes import Sizes


def numpy_spec_missing() -> str:
    """'' when tests/spec_numpy.py can be imported (a checkout's root on sys.path), else why not."""
    if importlib.util.find_spec("tests") is None or importlib.util.find_spec("tests.spec_numpy") is None:
        return "n/a (tests/spec_numpy.py is in a checkout of the repository only; run the bench from its root)"
    return ""


def numpy_step(eta, nu, ctrl, ref, dt):
    """ctrl_next by the plain numpy law (tests/spec_numpy.py) and the Euler step with the input clamp.

    tests/spec_numpy.py is the independent numpy transcription of the spec the
    tests use; run from the repository root, the bench imports it from there
    rather than keeping a second copy (elsewhere its rows are n/a:
    :func:`numpy_spec_missing`). It is the law without guards; on
    the benchmark's inputs the guards are inactive, so it computes the default
    step's numbers (checked in check_agreement).
    """
    from tests.spec_numpy import controller  # from a checkout's root only (see docstring)

    ctrl_dot, _ = controller(eta, nu, ctrl, ref)
    return np.column_stack(guards.euler_step(NUMPY, Config().options, list(ctrl.T), list(ctrl_dot.T), dt[:, 0]))


def _time_per_call(call: Callable[[int], None], n: int, rounds: int) -> list[float]:
    """ns per call over ``rounds`` repeats of ``n`` calls (one unmeasured warm-up call first)."""
    call(0)
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        for i in range(n):
            call(i)
        out.append((time.perf_counter_ns() - t0) / n)
    return out


def _time_per_row(call: Callable[[], None], n_rows: int, rounds: int) -> list[float]:
    """ns per row over ``rounds`` calls that each evaluate ``n_rows`` rows."""
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        call()
        out.append((time.perf_counter_ns() - t0) / n_rows)
    return out


def time_python(inp, step: ca.Function, sz: Sizes) -> dict[str, list[float]]:
    """ns per call (or per row, vectorised) over repeats, for each Python row."""
    from validation.sim.simulate import casadi_step

    m = len(inp)
    rows = [tuple(a[i : i + 1] for a in (inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt)) for i in range(m)]
    flat = [inp.row(i) for i in range(m)]
    res: dict[str, list[float]] = {}
    with_numpy = not numpy_spec_missing()
    if with_numpy:
        res["numpy_call"] = _time_per_call(lambda i: numpy_step(*rows[i % m]), sz.py_calls, sz.py_rounds)
    res["casadi_call"] = _time_per_call(lambda i: step(*flat[i % m]), sz.py_calls, sz.py_rounds)
    buf = casadi_step(step)
    res["casadi_buffer"] = _time_per_call(lambda i: buf(*flat[i % m]), 10 * sz.py_calls, sz.py_rounds)

    big = random_inputs(sz.vec_rows, np.random.default_rng(7))
    if with_numpy:
        res["numpy_vector"] = _time_per_row(
            lambda: numpy_step(big.eta, big.nu, big.ctrl, big.ref, big.dt), sz.vec_rows, sz.py_rounds
        )
    fmap = step.map(sz.vec_rows)
    args = [ca.DM(a.T) for a in (big.eta, big.nu, big.ctrl, big.ref, big.dt)]
    fmap(*args)  # warm-up
    res["casadi_map"] = _time_per_row(lambda: fmap(*args), sz.vec_rows, sz.py_rounds)
    return res


def python_rows(py: dict[str, list[float]], sz: Sizes, ref_ns: float) -> list[Row]:
    """The 'Python' group from time_python's timings, as ratios to our C double step (``ref_ns``).

    The numpy rows are n/a, with the reason, where time_python could not time them (outside a checkout).
    """
    group = "Python"

    def numpy_row(key: str, what: str, unit: str) -> Row:
        if key in py:
            return timing_row(key, group, what, py[key], ref_ns, unit)
        return Row(key, group, what, None, unit, note=numpy_spec_missing())

    return [
        numpy_row("numpy_call", "numpy per call (tests/spec_numpy.py + Euler step), 1-row arrays", "ns/call"),
        numpy_row("numpy_vector", f"numpy vectorised over {sz.vec_rows} rows, per row", "ns/row"),
        timing_row(
            "casadi_call",
            group,
            "CasADi Function uuv_dsmc_step called per call with numpy inputs",
            py["casadi_call"],
            ref_ns,
        ),
        timing_row(
            "casadi_buffer",
            group,
            "CasADi Function per call via its buffer interface (simulate.casadi_step)",
            py["casadi_buffer"],
            ref_ns,
        ),
        timing_row(
            "casadi_map", group, f"CasADi Function .map({sz.vec_rows}), per row", py["casadi_map"], ref_ns, "ns/row"
        ),
    ]
