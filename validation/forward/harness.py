"""The campaign's closed loop with a candidate controller: the campaign itself, or campaign_loop.c over a shim API.

A candidate that is a configuration of the shipped controller (the paper's
law, the supervisor with ``[forward]`` overrides) runs through the campaign
(:func:`run_row`: the exported C API, the loop's own mode counters); what
follows is the shim, for the candidates the configuration cannot express
(candidate (b), ``heading``).

``validation/sim/csrc/campaign_loop.c`` calls the controller only through
``uuv_dsmc_ctl_step`` / ``uuv_dsmc_f32_ctl_step``; here those come from
``csrc/shim_step.inc`` over a candidate's CasADi step, emitted for double and
for float (float: every libm call and literal made single precision, as the
exported float32 C computes). The loop itself, the plant, the noise drawn from
the run's keys, the delay, the lag and the metric accumulators are the
campaign's, unchanged, so a row here is the campaign's row of the same draw
with another controller. The supervisor's mode is counted per run by the shim
(switches, time in approach).
"""

from __future__ import annotations

import ctypes
import dataclasses
import hashlib
import os
import shutil
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from codegen.rewrite.float32 import float32_math
from symbolic.config import Config
from symbolic.guards import status_flag_names
from validation.campaign.engine import draws_of, setup_of
from validation.campaign.metrics import fallback_windows, row_metrics, windows_of
from validation.campaign.spec import RunSpec
from validation.host.build import HOST_FLAGS, build_shared
from validation.host.sil import GENERATED
from validation.sim.campaign_loop import CSRC as LOOP_CSRC
from validation.sim.campaign_loop import CampaignLoop, emit_campaign_plant
from validation.sim.plant import plant_parameters
from validation.sim.references import get_reference

from .candidates import Candidate

__all__ = [
    "SHIM",
    "STATS",
    "CONFIG_KINDS",
    "ShimLoop",
    "emit_candidate",
    "build_shim_loop",
    "loop_of",
    "run_row",
    "shim_row",
]

SHIM = Path(__file__).resolve().parent / "csrc"
#: The shim's per-run counters of the supervisor's mode (csrc/shim_api.h, FWD_N_STATS).
STATS = ("switches", "approach_steps", "final_tracking", "last_switch_step", "first_track_step")


def emit_candidate(fn64: ca.Function, fn32: ca.Function, out: Path) -> None:
    """Write fwd_step.c/.h (double) and fwd_step_f32.c/.h (float) and the two wrappers into ``out``."""
    for fn, real in ((fn64, "double"), (fn32, "float")):
        cg = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": True, "casadi_int": "int", "casadi_real": real})
        cg.add(fn)
        cg.generate(str(out) + "/")
        if real == "float":
            c = out / f"{fn.name()}.c"
            c.write_text(float32_math(c.read_text()))  # sinf for sin, 1.5f for 1.5: no double left
    for prefix, real, fn in (("uuv_dsmc", "double", fn64), ("uuv_dsmc_f32", "float", fn32)):
        (out / f"shim_{prefix}.c").write_text(
            f'#include "{fn.name()}.h"\n#define P {prefix}\n#define REAL {real}\n#define FN {fn.name()}\n'
            '#include "shim_step.inc"\n'
        )


class ShimLoop(CampaignLoop):
    """The campaign loop over a candidate, with the shim's per-run mode counters."""

    def __init__(self, library: Path):
        super().__init__(library)
        self._stats = {}
        for precision, prefix in (("double", "uuv_dsmc"), ("float32", "uuv_dsmc_f32")):
            fn = getattr(self._lib, f"{prefix}_fwd_stats")
            fn.argtypes = [ctypes.POINTER(ctypes.c_double)]
            fn.restype = None
            self._stats[precision] = fn

    def stats(self, precision: str) -> dict[str, float]:
        """The mode counters of the last run of ``precision`` (:data:`STATS`)."""
        out = (ctypes.c_double * len(STATS))()
        self._stats[precision](out)
        return dict(zip(STATS, out))


def build_shim_loop(cand: Candidate, cfg: Config, cache: Path) -> ShimLoop:
    """Emit and compile the loop for ``cand`` on controller configuration ``cfg`` into ``cache`` (keyed by its C).

    Built in a fresh temporary folder and renamed, so processes sharing ``cache`` never see half a build.
    """
    c = cand.config(cfg)
    nx, nf, mode = len(cand.extra(cfg)) + 5, len(status_flag_names(c.options)), cand.mode_index(cfg)
    cache.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".emit-", dir=cache))
    try:
        emit_candidate(cand.step_function(cfg, "fwd_step"), cand.step_function(cfg, "fwd_step_f32"), tmp)
        emit_campaign_plant(tmp)
        shutil.copy2(GENERATED / "uuv_dsmc_status.h", tmp / "uuv_dsmc_status.h")
        flags = (f"-DFWD_NX={nx}", f"-DFWD_NF={nf}", f"-DFWD_MODE={mode}")
        h = hashlib.sha256(" ".join(HOST_FLAGS + flags).encode())
        for p in sorted(tmp.iterdir()):
            h.update(p.name.encode() + p.read_bytes())
        for p in (*sorted(SHIM.iterdir()), LOOP_CSRC / "campaign_loop.c"):
            h.update(p.read_bytes())
        final = cache / f"loop-{h.hexdigest()[:16]}"
        if not (final / "libfwd_loop.so").is_file():
            sources = [
                LOOP_CSRC / "campaign_loop.c",
                tmp / "uuv_campaign_plant.c",
                tmp / "fwd_step.c",
                tmp / "fwd_step_f32.c",
                tmp / "shim_uuv_dsmc.c",
                tmp / "shim_uuv_dsmc_f32.c",
            ]
            # The shim's folder first: campaign_loop.c's "uuv_dsmc_api.h" must be the shim's.
            build_shared(sources, tmp / "libfwd_loop.so", extra_flags=(f"-I{SHIM}", f"-I{tmp}", *flags))
            try:
                os.rename(tmp, final)
            except OSError:  # another process finished first: its build is the same
                if not (final / "libfwd_loop.so").is_file():
                    raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return ShimLoop(final / "libfwd_loop.so")


_LOOPS: dict[tuple[Candidate, Config, str], ShimLoop] = {}


def loop_of(cand: Candidate, cfg: Config, cache: Path) -> ShimLoop:
    """The loop of ``cand`` on ``cfg``, built once per process."""
    key = (cand, cfg, str(cache))
    if key not in _LOOPS:
        _LOOPS[key] = build_shim_loop(cand, cfg, cache)
    return _LOOPS[key]


@lru_cache(maxsize=16)
def _reference_samples(scenario: str, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n + 1) * dt
    return t, get_reference(scenario).ref(t)


@dataclass
class Traces:
    """One run's arrays (for plots and tests): times, true state, tau, status bits, controller state."""

    t: np.ndarray
    X: np.ndarray
    tau: np.ndarray
    status: np.ndarray
    ctrl: np.ndarray
    ref: np.ndarray


def run_row(cand: Candidate, run: RunSpec, cache: Path, traces: bool = False) -> tuple[dict[str, Any], Traces | None]:
    """The campaign row of ``run`` with ``cand`` as controller, plus the mode counters; with ``traces``, the arrays.

    A candidate that is a configuration (``paper``, ``supervisor`` with its
    ``[forward]`` overrides) runs through the campaign itself
    (:func:`validation.campaign.engine.simulate`: the exported C API in the
    campaign loop, whose accumulators count the supervisor's mode); one that is
    not (``heading``: a term the configuration cannot express) through the
    shim (:func:`shim_row`). Either way: the campaign's setup, draws, windows
    and metrics.
    """
    if cand.kind in CONFIG_KINDS:
        return _campaign_row(cand, run, cache, traces)
    return shim_row(cand, run, cache, traces)


#: Candidate kinds that are a configuration of the shipped controller: the campaign runs them.
CONFIG_KINDS = ("paper", "supervisor")


def _mode_columns(switches: float, approach_steps: float, first_track_step: float, dt: float) -> dict[str, Any]:
    return {
        "switches": int(switches),
        "approach_time": approach_steps * dt,
        "first_track_t": first_track_step * dt if first_track_step >= 0 else np.nan,
    }


def _campaign_row(cand: Candidate, run: RunSpec, cache: Path, traces: bool) -> tuple[dict[str, Any], Traces | None]:
    from validation.campaign.engine import simulate

    sim = simulate(
        dataclasses.replace(run, controller=cand.config(run.controller)),
        record_ctrl=traces,
        cache_dir=Path(cache) / "campaign",
        traces=traces,
    )
    m = sim.metrics
    first = m["t_handover"] / run.dt if not np.isnan(m["t_handover"]) else -1.0
    row: dict[str, Any] = {
        "candidate": cand.name,
        **m,
        **_mode_columns(m["mode_switches"], m["n_approach"], first, run.dt),
    }
    tr = None
    if traces:
        res, k = sim.result, sim.result.completed
        tr = Traces(sim.t[: k + 1], res.X, res.tau, res.status, res.ctrl, sim.ref[: k + 1])
    return row, tr


def shim_row(cand: Candidate, run: RunSpec, cache: Path, traces: bool = False) -> tuple[dict[str, Any], Traces | None]:
    """:func:`run_row` through the shim (csrc/shim_api.h) over ``cand``'s CasADi step, for any candidate.

    As :func:`validation.campaign.engine.simulate`: the same setup, draws,
    windows and metrics, and the same second pass over shorter windows for a
    run that stopped before them.
    """
    loop = loop_of(cand, run.controller, cache)
    setup = setup_of(run)
    n = setup.n_steps
    t, ref = _reference_samples(run.scenario, run.dt, n)
    p = np.array(plant_parameters(setup.plant))
    x0 = np.array(setup.offset.plant_state(setup.reference), dtype=float)
    windows = windows_of(run.duration)

    def once(w):
        return loop.run(
            run.precision,
            run.dt,
            t,
            ref,
            None,
            x0,
            p,
            delay=run.delay,
            lag=run.lag,
            record_ctrl=traces,
            draws=draws_of(run),
            windows=w,
            traces=traces,
        )

    res = once(windows)
    again = fallback_windows(res.acc, windows, res.completed * run.dt)
    if again is not None:
        res = once(again)
    row: dict[str, Any] = {"candidate": cand.name, **row_metrics(res.acc, run.dt, n, run.converged_e_rms)}
    st = loop.stats(run.precision)
    row.update(_mode_columns(st["switches"], st["approach_steps"], st["first_track_step"], run.dt))
    tr = None
    if traces:
        k = res.completed
        tr = Traces(t[: k + 1], res.X, res.tau, res.status, res.ctrl, ref[: k + 1])
    return row, tr
