"""The campaign's closed loop in C: ``csrc/campaign_loop.c`` with the C API of both precisions and a parameterised plant.

What a robustness campaign varies and :mod:`.closed_loop` keeps fixed:
measurement noise and delay, an actuator first-order lag, the float32
controller (through ``uuv_dsmc_f32_ctl_step``, status bits per step) and the
plant's coefficients, which are a run-time vector (``p``, layout
:data:`validation.sim.plant.PLANT_PARAMS`) so one library serves every draw.

The build folder receives ``uuv_campaign_plant.c``/``.h`` (the two plant
steps of :func:`~validation.sim.plant.param_plant_step_function` and
:func:`~validation.sim.plant.lagged_plant_step_function`, emitted by CasADi)
and the shared library; the controller sources come from ``ctl_dir`` (the
committed ``generated/`` or an export of another configuration).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from validation.host.build import build_shared

from .closed_loop import CSRC
from .plant import PLANT_PARAMS, lagged_plant_step_function, param_plant_step_function

__all__ = ["PRECISIONS", "CONTROLLER_SOURCES", "LoopResult", "CampaignLoop", "emit_campaign_plant", "loop_sources", "build_campaign_loop"]

#: Controller precision -> the loop's C function.
PRECISIONS = {"double": "uuv_campaign_loop", "float32": "uuv_campaign_loop_f32"}
#: The controller files the loop links, both precisions.
CONTROLLER_SOURCES = ("uuv_dsmc.c", "uuv_dsmc_api.c", "uuv_dsmc_f32.c", "uuv_dsmc_f32_api.c")
#: Largest measurement delay the loop accepts [control periods].
MAX_DELAY = 2


def emit_campaign_plant(build_dir: Path, substeps: int = 1) -> Path:
    """Write ``uuv_campaign_plant.c``/``.h`` (uuv_plant_p_step, uuv_plant_lag_step) into ``build_dir``."""
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator("uuv_campaign_plant.c", {"with_header": True, "casadi_int": "int"})
    cg.add(param_plant_step_function(substeps))
    cg.add(lagged_plant_step_function(substeps))
    cg.generate(str(build_dir) + "/")
    return build_dir / "uuv_campaign_plant.c"


def loop_sources(ctl_dir: Path, plant_c: Path) -> list[Path]:
    """Every C file of the campaign library (the hash of their text keys a worker's cache)."""
    return [CSRC / "campaign_loop.c", *(Path(ctl_dir) / n for n in CONTROLLER_SOURCES), Path(plant_c)]


@dataclass
class LoopResult:
    """One run's arrays (cut at ``completed``, like :class:`validation.sim.simulate.Trajectory`)."""

    X: np.ndarray  # (completed + 1, 6) true plant state
    tau: np.ndarray  # (completed, 2) controller output held over each period
    status: np.ndarray  # (completed,) API status bits per step (uint32)
    ctrl: np.ndarray | None  # (completed + 1, 5) controller state, if asked for
    completed: int


class CampaignLoop:
    """``uuv_campaign_loop`` (double) and ``uuv_campaign_loop_f32`` from one built library."""

    def __init__(self, library: Path):
        self.library = Path(library)
        self._lib = ctypes.CDLL(str(self.library))
        dp = ctypes.POINTER(ctypes.c_double)
        self._fns = {}
        for precision, name in PRECISIONS.items():
            fn = getattr(self._lib, name)
            fn.argtypes = [ctypes.c_int, ctypes.c_double, dp, dp, dp, dp, ctypes.c_int, dp, ctypes.c_double, dp, dp, dp,
                           ctypes.POINTER(ctypes.c_uint32)]  # fmt: skip
            fn.restype = ctypes.c_int
            self._fns[precision] = fn

    def run(
        self,
        precision: str,
        dt: float,
        t: np.ndarray,
        ref: np.ndarray,
        lam: np.ndarray,
        X0: np.ndarray,
        p: np.ndarray,
        noise: np.ndarray | None = None,
        delay: int = 0,
        lag: float = 0.0,
        record_ctrl: bool = False,
    ) -> LoopResult:
        """One run from plant state ``X0``; ``lag`` = actuator time constant T [s] (0: none)."""
        if precision not in self._fns:
            raise ValueError(f"precision {precision!r}: must be one of {', '.join(self._fns)}")
        if not 0 <= delay <= MAX_DELAY:
            raise ValueError(f"delay {delay}: must be 0 to {MAX_DELAY} control periods")
        if not (lag >= 0 and np.isfinite(lag)):
            raise ValueError(f"lag {lag}: must be a finite time constant >= 0 s")
        n = len(t) - 1
        t = np.ascontiguousarray(t, dtype=np.float64)
        arrays = {"ref": (ref, (n + 1, 6)), "lam": (lam, (n, 3)), "p": (p, (len(PLANT_PARAMS),))}
        if noise is not None:
            arrays["noise"] = (noise, (n + 1, 6))
        for name, (a, shape) in arrays.items():
            if a.shape != shape or a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError(f"{name}: need a C-contiguous float64 array of shape {shape}, got {a.shape} {a.dtype}")
        # empty, not NaN-filled: the C writes every sample up to the one returned, and the rest is cut off
        X = np.empty((n + 1, 6))
        X[0] = X0
        tau = np.empty((n, 2))
        status = np.empty(n, dtype=np.uint32)
        ctrl = np.empty((n + 1, 5)) if record_ctrl else None
        dp = ctypes.POINTER(ctypes.c_double)

        def ptr(a: np.ndarray | None):
            return None if a is None else a.ctypes.data_as(dp)

        done = self._fns[precision](
            n, float(dt), ptr(t), ptr(ref), ptr(lam), ptr(noise), int(delay), ptr(p), 1.0 / lag if lag > 0 else 0.0,
            ptr(X), ptr(tau), ptr(ctrl), status.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)),
        )  # fmt: skip
        if done < 0:
            raise RuntimeError("a generated plant function in the campaign loop reported an error")
        return LoopResult(X[: done + 1], tau[:done], status[:done], None if ctrl is None else ctrl[: done + 1], done)


def build_campaign_loop(ctl_dir: Path, build_dir: Path, plant_c: Path | None = None) -> CampaignLoop:
    """Compile the campaign loop with the controller in ``ctl_dir`` into ``build_dir``; emits the plant unless given."""
    build_dir = Path(build_dir)
    plant_c = Path(plant_c) if plant_c is not None else emit_campaign_plant(build_dir)
    lib = build_shared(
        loop_sources(ctl_dir, plant_c),
        build_dir / "libuuv_campaign_loop.so",
        extra_flags=(f"-I{ctl_dir}", f"-I{plant_c.parent}"),
    )
    return CampaignLoop(lib)
