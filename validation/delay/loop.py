"""The closed loop with the delay-compensating controller: ``csrc/delay_loop.c``, one C call a run.

The controller step is :func:`symbolic.law.controller_step` over CasADi
(:func:`controller_function`), emitted by CasADi's own code generator (double,
no post-processing: this is the law's arithmetic, not the shipped C); the
plant is the campaign's (:func:`validation.sim.campaign_loop.emit_campaign_plant`:
model (1) with run-time coefficients, RK4 over the period, optional actuator
lag); delay, lag and noise are applied as ``campaign_loop.c`` applies them.
One library per (delay_steps, disturbance model), built once per process.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import atexit
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from codegen.domain import DOMAIN
from symbolic.backend import CASADI, Backend
from symbolic.config import Config
from symbolic.law import controller_step, law_quantities
from symbolic.model import d11, d22, d33
from symbolic.predictor import PredictionBox, ZERO_DISTURBANCE, history_size
from symbolic.signals import CTRL, Signals, measured_rates
from validation.host.build import build_shared
from validation.sim.campaign_loop import emit_campaign_plant
from validation.sim.plant import PLANT_PARAMS

__all__ = [
    "BOX",
    "DISTURBANCE_MODELS",
    "MAX_DELAY",
    "lumped_disturbance_estimate",
    "controller_function",
    "LoopRun",
    "DelayLoop",
    "delay_loop",
]

CSRC = Path(__file__).resolve().parent / "csrc"
#: The prediction's box: the C API's input domain (codegen/domain.py).
BOX = PredictionBox(DOMAIN.vel.limit, DOMAIN.yaw_rate.limit)
#: Largest measurement delay the C loop accepts (its ring; MAX_DELAY in delay_loop.c).
MAX_DELAY = 16
#: What the predictor adds to the nominal model (1) over the horizon: nothing, or the disturbances implied by F_hat.
DISTURBANCE_MODELS = ("none", "F_hat")


def lumped_disturbance_estimate(m: Backend, cfg: Config, s: Signals) -> tuple[Any, Any, Any]:
    """tau_w implied by the estimates at the measured signals: F_i's definition (13), (25), (33) solved for tau_wi.

    F1 = m22 v r - d11 u + tau_w1 - m11 ud_dot, F2 = -m11 u r - d22 v + tau_w2,
    F3 = (m11 - m22) u v - d33 r + tau_w3 - m33 rd_dot, with F_i_hat for F_i;
    ud_dot is known exactly from the measured rates (ud depends on the pose and
    the reference only), rd_dot is not (it needs the body accelerations and the
    third reference derivative) and is taken as 0. The experiment's variant
    ``F_hat`` (docs/delay.md); the shipped predictor uses the nominal model alone.
    """
    p = cfg.vehicle
    q = law_quantities(m, cfg, s)
    ud_dot = m.time_derivative(q.ud, measured_rates(m, s))
    w1 = s.F1_hat - (p.m22 * s.v * s.r - d11(m, p, s.u) * s.u) + p.m11 * ud_dot
    w2 = s.F2_hat - (-p.m11 * s.u * s.r - d22(m, p, s.v) * s.v)
    w3 = s.F3_hat - ((p.m11 - p.m22) * s.u * s.v - d33(m, p, s.r) * s.r)
    return (w1, w2, w3)


def controller_function(cfg: Config, disturbance: str = "none", name: str = "delay_ctl") -> ca.Function:
    """``name(eta[3], nu[3], ctrl[5], hist[3N], ref[6], dt) -> (ctrl_next[5], hist_next[3N], pred[6])``.

    pred = the (eta, nu) the law ran on (the measurement itself for N = 0).
    """
    if disturbance not in DISTURBANCE_MODELS:
        raise ValueError(f"disturbance {disturbance!r}: must be one of {', '.join(DISTURBANCE_MODELS)}")
    s, vecs = Signals.casadi()
    n = cfg.options.delay_steps
    hv, dt = ca.SX.sym("hist", history_size(cfg)), ca.SX.sym("dt")
    tau_w = lumped_disturbance_estimate(CASADI, cfg, s) if disturbance == "F_hat" else ZERO_DISTURBANCE
    step = controller_step(CASADI, cfg, s, [hv[i] for i in range(history_size(cfg))], dt, box=BOX, tau_w=tau_w)
    sig, k = step.signals, len(CTRL)
    outs = [
        ca.vertcat(*step.ctrl_next[:k]),
        ca.vertcat(*step.ctrl_next[k:]) if n else ca.SX(0, 1),
        ca.vertcat(sig.x, sig.y, sig.psi, sig.u, sig.v, sig.r),
    ]
    return ca.Function(
        name,
        [vecs["eta"], vecs["nu"], vecs["ctrl"], hv, vecs["ref"], dt],
        ca.cse(outs),
        ["eta", "nu", "ctrl", "hist", "ref", "dt"],
        ["ctrl_next", "hist_next", "pred"],
    )


@dataclass
class LoopRun:
    """One run: samples 0..completed of the true plant state, the held inputs and the controller's predictions."""

    completed: int
    X: np.ndarray  # (completed + 1, 6)
    tau: np.ndarray  # (completed, 2)
    pred: np.ndarray  # (completed, 6): what the law ran on at step k, against X[k]


_dp = ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray | None):
    return None if a is None else a.ctypes.data_as(_dp)


class DelayLoop:
    """``delay_loop`` of one built library (one controller: delay_steps and disturbance model fixed)."""

    def __init__(self, library: Path, cfg: Config, disturbance: str):
        self.library, self.cfg, self.disturbance = Path(library), cfg, disturbance
        self._lib = ctypes.CDLL(str(self.library))
        fn = self._lib.delay_loop
        fn.argtypes = [ctypes.c_int, ctypes.c_double, ctypes.c_int, ctypes.c_int, ctypes.c_double, *([_dp] * 10)]
        fn.restype = ctypes.c_int
        self._fn = fn

    def run(
        self,
        dt: float,
        t: np.ndarray,
        ref: np.ndarray,
        p: np.ndarray,
        x0: np.ndarray,
        lam: np.ndarray,
        noise: np.ndarray | None = None,
        delay: int = 0,
        lag: float = 0.0,
        hist0: np.ndarray | None = None,
    ) -> LoopRun:
        """One run from plant state ``x0``; ``delay`` periods of measurement delay,
        actuator lag ``lag`` [s] (0: none)."""
        n = len(t) - 1
        nh = history_size(self.cfg)
        if not 0 <= delay <= MAX_DELAY:
            raise ValueError(f"delay {delay}: must be 0 to {MAX_DELAY} control periods")
        arrays = {
            "t": (t, (n + 1,)),
            "ref": (ref, (n + 1, 6)),
            "p": (p, (len(PLANT_PARAMS),)),
            "x0": (x0, (6,)),
            "lam": (lam, (n, 3)),
        }
        if noise is not None:
            arrays["noise"] = (noise, (n + 1, 6))
        if hist0 is not None:
            arrays["hist0"] = (hist0, (nh,))
        for key, (a, shape) in arrays.items():
            if a.shape != shape or a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError(f"{key}: need a C-contiguous float64 array of shape {shape}, got {a.shape} {a.dtype}")
        X, tau, pred = np.empty((n + 1, 6)), np.empty((n, 2)), np.empty((n, 6))
        inv_lag = 1.0 / lag if lag > 0 else 0.0
        done = self._fn(
            n,
            float(dt),
            int(delay),
            nh,
            inv_lag,
            _ptr(t),
            _ptr(ref),
            _ptr(p),
            _ptr(x0),
            _ptr(lam),
            _ptr(noise),
            _ptr(hist0),
            _ptr(X),
            _ptr(tau),
            _ptr(pred),
        )
        if done < 0:
            raise RuntimeError(f"{self.library}: delay_loop reported an error (a generated function or its arguments)")
        return LoopRun(done, X[: done + 1], tau[:done], pred[:done])


_BUILT: dict[tuple[Config, str], DelayLoop] = {}
_BUILD_ROOT: list[Path] = []


def _build_root() -> Path:
    if not _BUILD_ROOT:
        d = Path(tempfile.mkdtemp(prefix="uuv_delay_loop_"))
        atexit.register(shutil.rmtree, d, True)
        emit_campaign_plant(d)
        _BUILD_ROOT.append(d)
    return _BUILD_ROOT[0]


def delay_loop(cfg: Config, disturbance: str = "none") -> DelayLoop:
    """The loop of controller ``cfg`` (its options.delay_steps) with the predictor's ``disturbance`` model,
    built once."""
    key = (cfg, disturbance)
    if key in _BUILT:
        return _BUILT[key]
    root = _build_root()
    d = Path(tempfile.mkdtemp(prefix="ctl_", dir=root))
    cg = ca.CodeGenerator("delay_ctl.c", {"with_header": True, "casadi_int": "int"})
    cg.add(controller_function(cfg, disturbance))
    cg.generate(str(d) + "/")
    lib = build_shared(
        [CSRC / "delay_loop.c", d / "delay_ctl.c", root / "uuv_campaign_plant.c"],
        d / "libdelay_loop.so",
        extra_flags=(f"-I{d}", f"-I{root}"),
    )
    _BUILT[key] = loop = DelayLoop(lib, cfg, disturbance)
    return loop
