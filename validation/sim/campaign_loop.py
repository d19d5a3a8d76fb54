"""The campaign's closed loop in C: ``csrc/campaign_loop.c``
with the C API of both precisions and a parameterised plant.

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

An external plant (a plant FMU, a Python plant: :mod:`validation.sim.plants`)
runs in the same loop through :class:`PlantInterface`, two C function
pointers the run passes in (``plant=``); the built-in plant stays the default
and its lines are untouched by it.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from codegen.precision import NAMES, PRECISIONS as _CONTROLLERS, by_name
from validation.host.build import build_shared

from .closed_loop import CSRC
from .plant import PLANT_PARAMS, lagged_plant_step_function, param_plant_step_function

__all__ = [
    "PRECISIONS",
    "loop_function",
    "CONTROLLER_SOURCES",
    "ACCUMULATORS",
    "Draws",
    "Windows",
    "LoopResult",
    "PLANT_RESET",
    "PLANT_STEP",
    "PlantInterface",
    "CampaignLoop",
    "emit_campaign_plant",
    "loop_sources",
    "build_campaign_loop",
]

#: The precisions the loop runs the controller in, by name (codegen.precision).
PRECISIONS = NAMES
#: The controller files the loop links, both precisions.
CONTROLLER_SOURCES = tuple(name for p in _CONTROLLERS for name in p.sources)


def loop_function(precision: str) -> str:
    """The loop's C function for the controller precision called ``precision`` (campaign_loop.c)."""
    return "uuv_campaign_loop" + by_name(precision).tag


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


#: The loop's metric accumulators, in the order of ``enum uuv_campaign_metric`` in campaign_loop.c
#: (``validation.campaign.metrics`` turns them into a table row). ``bit0``..``bit6``: steps with status bit i;
#: ``mode_switches``, ``first_track_t``: the forward supervisor's (0 and NaN without options.forward).
ACCUMULATORS = (
    "completed",
    "n_last",
    "sum_e2_last",
    "n_half",
    "sum_e2_half",
    "t_reach",
    "max_e2_after",
    "ahead_last",
    "n_behind",
    "psi_e_abs_final",
    "peak_tau_u",
    "peak_tau_r",
    "tv_tau_u",
    "tv_tau_r",
    "sum_abs_tau_u",
    "sum_abs_tau_r",
    "bit0",
    "bit1",
    "bit2",
    "bit3",
    "bit4",
    "bit5",
    "reverse_first_t",
    "reverse_last_t",
    "n_last_steps",
    "reverse_last_steps",
    "bit6",
    "mode_switches",
    "first_track_t",
)
#: Sensors in the measurement order of the loop (its noise streams 0..5).
N_SENSORS = 6


@dataclass(frozen=True)
class Draws:
    """Random numbers the loop draws itself, per step, from its counter-based generator (campaign_loop.c).

    Disturbance noise lambda_i of (45) = ``lam_std`` x stream i (i = 0..2) of key ``lam_key``; sensor noise
    = ``noise_std[i]`` x stream i (i = 0..5, SENSORS order) of key ``noise_key``. Keys are 64-bit words.
    """

    lam_key: int
    lam_std: float
    noise_key: int
    noise_std: tuple[float, ...]


@dataclass(frozen=True)
class Windows:
    """Metric windows [s]: samples with t >= ``last`` (the last quarter), t >= ``half``;
    e^2 < ``reach2`` [m^2] reached."""

    last: float
    half: float
    reach2: float = 1.0


@dataclass
class LoopResult:
    """One run: its metric accumulators and, where asked, its arrays (cut at ``completed``, like
    :class:`validation.sim.simulate.Trajectory`)."""

    completed: int
    acc: dict[str, float]  # ACCUMULATORS
    X: np.ndarray | None = None  # (completed + 1, 6) true plant state
    tau: np.ndarray | None = None  # (completed, 2) controller output held over each period
    status: np.ndarray | None = None  # (completed,) API status bits per step (uint32)
    ctrl: np.ndarray | None = None  # (completed + 1, n_ctrl) the whole controller state, if asked for
    lam: np.ndarray | None = None  # (completed, 3) disturbance noise applied
    thrust: np.ndarray | None = None  # (completed, 2) what the actuators delivered (an external plant's report)


_dp = ctypes.POINTER(ctypes.c_double)

#: ``int reset(void *ctx, const double x0[6], double t0, double dt)`` (campaign_loop.c's uuv_campaign_plant).
PLANT_RESET = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, _dp, ctypes.c_double, ctypes.c_double)
#: ``int step(void *ctx, double t, double dt, const double tau[2], double x_next[6], double thrust[2])``.
PLANT_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, _dp, _dp, _dp)


class PlantInterface(ctypes.Structure):
    """``struct uuv_campaign_plant``: an external plant's context and its reset and step (0: ok)."""

    _fields_ = [("ctx", ctypes.c_void_p), ("reset", PLANT_RESET), ("step", PLANT_STEP)]


class _In(ctypes.Structure):
    _fields_ = [
        ("n", ctypes.c_int),
        ("dt", ctypes.c_double),
        ("delay", ctypes.c_int),
        ("inv_lag", ctypes.c_double),
        ("t", _dp),
        ("ref", _dp),
        ("p", _dp),
        ("x0", _dp),
        ("lam", _dp),
        ("lam_key", ctypes.c_uint64),
        ("lam_std", ctypes.c_double),
        ("noise", _dp),
        ("noise_key", ctypes.c_uint64),
        ("noise_std", ctypes.c_double * N_SENSORS),
        ("t_last", ctypes.c_double),
        ("t_half", ctypes.c_double),
        ("reach2", ctypes.c_double),
        ("plant", ctypes.POINTER(PlantInterface)),
    ]


class _Out(ctypes.Structure):
    _fields_ = [
        ("X", _dp),
        ("tau", _dp),
        ("ctrl", _dp),
        ("status", ctypes.POINTER(ctypes.c_uint32)),
        ("lam", _dp),
        ("metrics", _dp),
        ("thrust", _dp),
    ]


def _ptr(a: np.ndarray | None):
    return None if a is None else a.ctypes.data_as(_dp)


class CampaignLoop:
    """``uuv_campaign_loop`` (double) and ``uuv_campaign_loop_f32`` from one built library."""

    def __init__(self, library: Path):
        self.library = Path(library)
        self._lib = ctypes.CDLL(str(self.library))
        n_acc = self._lib.uuv_campaign_n_metrics()
        if n_acc != len(ACCUMULATORS):  # the C enum and the Python names must agree
            raise RuntimeError(f"{self.library}: {n_acc} metric accumulators in C, {len(ACCUMULATORS)} named in Python")
        self._fns = {}
        for precision in PRECISIONS:
            fn = getattr(self._lib, loop_function(precision))
            fn.argtypes = [ctypes.POINTER(_In), ctypes.POINTER(_Out)]
            fn.restype = ctypes.c_int
            self._fns[precision] = fn
        self.n_ctrl = self._lib.uuv_campaign_n_ctrl()  # entries of the controller state (controller_state(cfg))
        g = self._lib.uuv_campaign_gaussian
        g.argtypes = [ctypes.c_uint64, ctypes.c_int, ctypes.c_int64, ctypes.c_int64, _dp]
        g.restype = None

    def gaussian(self, key: int, stream: int, n: int, k0: int = 0) -> np.ndarray:
        """Numbers k0..k0+n-1 of ``stream`` of ``key``: what the loop draws at those steps (before scaling)."""
        out = np.empty(n)
        self._lib.uuv_campaign_gaussian(key, stream, k0, n, _ptr(out))
        return out

    def run(
        self,
        precision: str,
        dt: float,
        t: np.ndarray,
        ref: np.ndarray,
        lam: np.ndarray | None,
        X0: np.ndarray,
        p: np.ndarray,
        noise: np.ndarray | None = None,
        delay: int = 0,
        lag: float = 0.0,
        record_ctrl: bool = False,
        *,
        draws: Draws | None = None,
        windows: Windows | None = None,
        traces: bool = True,
        plant: "PlantInterface | None" = None,
    ) -> LoopResult:
        """One run from plant state ``X0``; ``lag`` = actuator time constant T [s] (0: none).

        ``lam``/``noise`` None: drawn by the loop as ``draws`` says (no ``draws``: none).
        ``windows`` default: the last quarter and half of t. ``traces`` False: metrics only (a campaign run).
        ``plant``: an external plant in place of the built-in one (``p`` and ``lam`` then act on nothing);
        a failure of its step is a RuntimeError.
        """
        if precision not in self._fns:
            raise ValueError(f"precision {precision!r}: must be one of {', '.join(self._fns)}")
        if not 0 <= delay <= MAX_DELAY:
            raise ValueError(f"delay {delay}: must be 0 to {MAX_DELAY} control periods")
        if not (lag >= 0 and np.isfinite(lag)):
            raise ValueError(f"lag {lag}: must be a finite time constant >= 0 s")
        n = len(t) - 1
        t = np.ascontiguousarray(t, dtype=np.float64)
        x0 = np.ascontiguousarray(X0, dtype=np.float64)
        arrays = {"ref": (ref, (n + 1, 6)), "p": (p, (len(PLANT_PARAMS),)), "X0": (x0, (6,))}
        if lam is not None:
            arrays["lam"] = (lam, (n, 3))
        if noise is not None:
            arrays["noise"] = (noise, (n + 1, 6))
        for name, (a, shape) in arrays.items():
            if a.shape != shape or a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError(f"{name}: need a C-contiguous float64 array of shape {shape}, got {a.shape} {a.dtype}")
        w = windows or Windows(0.75 * t[-1], 0.5 * t[-1])
        d = draws or Draws(0, 0.0, 0, (0.0,) * N_SENSORS)
        if len(d.noise_std) != N_SENSORS:
            raise ValueError(f"draws.noise_std: need {N_SENSORS} standard deviations, got {len(d.noise_std)}")
        inp = _In(
            n,
            float(dt),
            int(delay),
            1.0 / lag if lag > 0 else 0.0,
            _ptr(t),
            _ptr(ref),
            _ptr(p),
            _ptr(x0),
            _ptr(lam),
            d.lam_key,
            d.lam_std,
            _ptr(noise),
            d.noise_key,
            (ctypes.c_double * N_SENSORS)(*d.noise_std),
            w.last,
            w.half,
            w.reach2,
            None if plant is None else ctypes.pointer(plant),
        )
        acc = np.empty(len(ACCUMULATORS))
        # empty, not NaN-filled: the C writes every sample up to the one returned, and the rest is cut off
        X = np.empty((n + 1, 6)) if traces else None
        tau = np.empty((n, 2)) if traces else None
        status = np.empty(n, dtype=np.uint32) if traces else None
        lam_out = np.empty((n, 3)) if traces else None
        ctrl = np.empty((n + 1, self.n_ctrl)) if record_ctrl else None
        thrust = np.empty((n, 2)) if traces else None
        out = _Out(
            _ptr(X),
            _ptr(tau),
            _ptr(ctrl),
            None if status is None else status.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)),
            _ptr(lam_out),
            _ptr(acc),
            _ptr(thrust),
        )
        done = self._fns[precision](ctypes.byref(inp), ctypes.byref(out))
        if done < 0:
            what = "the external plant's reset or step" if plant is not None else "a generated plant function"
            raise RuntimeError(f"{what} in the campaign loop reported an error")

        def cut(a: np.ndarray | None, k: int) -> np.ndarray | None:
            return None if a is None else a[:k]

        return LoopResult(
            done,
            dict(zip(ACCUMULATORS, acc.tolist())),
            cut(X, done + 1),
            cut(tau, done),
            cut(status, done),
            cut(ctrl, done + 1),
            cut(lam_out, done),
            cut(thrust, done),
        )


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
