"""The closed loop of the paper's section 4: sampled controller, RK4 plant, disturbances, one run.

Two engines run the same loop on the same inputs (reference samples and noise
drawn beforehand, :class:`Setup`):

* :func:`run_python`: a Python loop over any controller ``step(eta, nu, ctrl,
  ref, dt) -> (ctrl_next, tau)`` callable, i.e. the CasADi function
  (:func:`casadi_step`, CasADi's own evaluator) or the compiled C through the
  SIL library (:class:`validation.host.sil.CompiledController`); the plant is
  :func:`validation.sim.plant.plant_step` over scalar ``math``.
* :func:`run_c`: the whole loop in C (:mod:`validation.sim.closed_loop`): the
  compiled ``uuv_dsmc_step`` and the CasADi-emitted plant step, one ctypes
  call per run. This is the fast path, engine (a) of the validation.

Timing of the loop (both engines): at sample t_k the controller reads the
plant state and the reference at t_k and its own state ctrl_k and returns
ctrl_{k+1} = ctrl_k + dt ctrl_dot_k; the returned tau = ctrl_{k+1}[0:2] is
held on the plant over [t_k, t_k + dt] (the step's contract: tau is what to
apply now). Runs stop early, and say so, if the controller or the plant
returns a non-finite number (rd (26) is singular at cos(psi_e) = 0).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import casadi as ca
import numpy as np

from symbolic.config import Config

from .disturbances import draw_lambda
from .plant import MATH, PlantSpec, plant_step
from .references import Reference

__all__ = [
    "InitialOffset",
    "Setup",
    "Trajectory",
    "StepFn",
    "casadi_step",
    "run_python",
    "run_c",
    "run_c_batch",
    "trajectory_until",
]

StepFn = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class InitialOffset:
    """Initial vehicle pose relative to the reference's start, in the reference's frame at t = 0.

    ``behind`` metres along minus the tangent, ``left`` metres along the
    tangent turned +90 degrees, heading ``psi_d(0) + heading``; velocities and
    controller state zero (section 4: "initial velocities are (0, 0, 0)").
    Default: 15 m behind, 10 m left, +0.3 rad, i.e. turned further away from
    the path (the harder of the two signs).
    """

    behind: float = 15.0
    left: float = 10.0
    heading: float = -0.3

    def plant_state(self, reference: Reference) -> np.ndarray:
        """(x, y, psi, u, v, r) at t = 0."""
        r0 = reference.ref(0.0)[0]
        psi_d = math.atan2(r0[3], r0[2])
        tx, ty = math.cos(psi_d), math.sin(psi_d)
        x = r0[0] - self.behind * tx - self.left * ty
        y = r0[1] - self.behind * ty + self.left * tx
        return np.array([x, y, psi_d + self.heading, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class Setup:
    """Everything a run depends on except the controller: reference, plant, period, start, noise seed."""

    reference: Reference
    plant: PlantSpec
    dt: float = 0.01
    duration: float | None = None
    offset: InitialOffset = field(default_factory=InitialOffset)
    seed: int = 2015
    substeps: int = 1
    noise_std: float = 1.0  # standard deviation of lambda_i in (45); 0 switches the noise off

    def __post_init__(self) -> None:
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt = {self.dt!r}: must be a positive number of seconds")
        if self.substeps < 1:
            raise ValueError(f"substeps = {self.substeps!r}: must be >= 1")
        if not (self.noise_std >= 0 and math.isfinite(self.noise_std)):
            raise ValueError(f"noise_std = {self.noise_std!r}: must be a finite number >= 0")

    @classmethod
    def paper(cls, reference: Reference, cfg: Config, **kw) -> "Setup":
        """Section 4's plant (10 % heavier than ``cfg.vehicle``) on ``reference``."""
        return cls(reference, PlantSpec.paper(cfg.vehicle), **kw)

    def with_(self, **changes) -> "Setup":
        return replace(self, **changes)

    @property
    def horizon(self) -> float:
        return self.reference.duration if self.duration is None else self.duration

    @property
    def n_steps(self) -> int:
        return int(round(self.horizon / self.dt))

    def times(self) -> np.ndarray:
        """Sample times t_k = k dt, k = 0..n_steps."""
        return np.arange(self.n_steps + 1) * self.dt

    def noise(self) -> np.ndarray:
        """lambda_k, (n_steps, 3): one draw per control period from ``seed`` (disturbances (45))."""
        return self.noise_std * draw_lambda(self.n_steps, self.seed)


@dataclass
class Trajectory:
    """One run: samples k = 0..n of time, plant state, controller state; per period k = 0..n-1 the input held.

    ``tau[k]`` and ``lam[k]`` act over [t_k, t_{k+1}]. If the run stopped at a
    non-finite value, ``completed`` < ``setup.n_steps`` and the arrays are cut there.
    """

    setup: Setup
    engine: str
    t: np.ndarray
    X: np.ndarray
    ctrl: np.ndarray
    tau: np.ndarray
    ref: np.ndarray
    lam: np.ndarray
    wall_time: float
    completed: int

    @property
    def finished(self) -> bool:
        return self.completed == self.setup.n_steps

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.completed * self.setup.dt / self.wall_time if self.wall_time > 0 else math.inf


def casadi_step(step: ca.Function) -> StepFn:
    """The CasADi function ``uuv_dsmc_step`` as a step callable, evaluated by CasADi's own evaluator.

    Uses CasADi's buffer interface (one call ~1 us instead of ~50 us through
    DM conversion), so the cross-check engine stays usable for full runs.
    """
    buf, evaluate = step.buffer()
    ins = [np.zeros(step.nnz_in(i)) for i in range(step.n_in())]
    outs = [np.zeros(step.nnz_out(i)) for i in range(step.n_out())]
    for i, a in enumerate(ins):
        buf.set_arg(i, memoryview(a))
    for i, a in enumerate(outs):
        buf.set_res(i, memoryview(a))

    def call(eta, nu, ctrl, ref, dt):
        for dst, src in zip(ins, (eta, nu, ctrl, ref, dt)):
            dst[:] = src
        evaluate()
        return outs[0].copy(), outs[1].copy()

    call._keep = (buf, ins, outs)  # the buffer must outlive every call: it owns the evaluation memory
    return call


def _initial_arrays(setup: Setup, ctrl0: np.ndarray | None, n_ctrl: int = 5):
    n = setup.n_steps
    X = np.full((n + 1, 6), np.nan)
    ctrl = np.full((n + 1, n_ctrl), np.nan)
    tau = np.full((n, 2), np.nan)
    X[0] = setup.offset.plant_state(setup.reference)
    ctrl[0] = np.zeros(n_ctrl) if ctrl0 is None else np.asarray(ctrl0, dtype=float)
    return X, ctrl, tau


def trajectory_until(setup, engine, t, X, ctrl, tau, ref, lam, wall, done) -> Trajectory:
    """The Trajectory of a run's arrays up to step ``done`` (the last finite state; ``done`` periods applied)."""
    return Trajectory(
        setup,
        engine,
        t[: done + 1],
        X[: done + 1],
        ctrl[: done + 1],
        tau[:done],
        ref[: done + 1],
        lam[:done],
        wall,
        done,
    )


def run_python(setup: Setup, step: StepFn, engine: str = "python", ctrl0: np.ndarray | None = None) -> Trajectory:
    """The closed loop as a Python loop around controller ``step``; plant by :func:`plant_step` over ``math``."""
    t = setup.times()
    ref = setup.reference.ref(t)
    lam = setup.noise()
    X, ctrl, tau = _initial_arrays(setup, ctrl0)
    dt, dt_arr, plant, sub = setup.dt, np.array([setup.dt]), setup.plant, setup.substeps
    done = setup.n_steps
    t0 = time.perf_counter()
    x = tuple(X[0].tolist())
    for k in range(setup.n_steps):
        c_next, tk = step(X[k, :3], X[k, 3:], ctrl[k], ref[k], dt_arr)
        if not (np.all(np.isfinite(c_next)) and np.all(np.isfinite(tk))):
            done = k
            break
        ctrl[k + 1], tau[k] = c_next, tk
        x = plant_step(MATH, plant, x, (float(tk[0]), float(tk[1])), tuple(lam[k].tolist()), float(t[k]), dt, sub)
        X[k + 1] = x
        if not all(map(math.isfinite, x)):
            done = k  # as the C loop: step k failed, keep samples 0..k
            break
    wall = time.perf_counter() - t0
    return trajectory_until(setup, engine, t, X, ctrl, tau, ref, lam, wall, done)


def run_c(setup: Setup, loop, ctrl0: np.ndarray | None = None, ref: np.ndarray | None = None) -> Trajectory:
    """The closed loop in C: one call into ``loop`` (a :class:`validation.sim.closed_loop.ClosedLoop`).

    ``ref`` may pass the reference samples precomputed (batches over one reference).
    """
    if loop.plant != setup.plant or loop.substeps != setup.substeps:
        raise ValueError("the C loop was built for another plant or number of substeps than this setup")
    t = setup.times()
    ref = setup.reference.ref(t) if ref is None else ref
    lam = setup.noise()
    X, ctrl, tau = _initial_arrays(setup, ctrl0, loop.n_ctrl)
    t0 = time.perf_counter()
    done = loop.run(setup.dt, t, ref, lam, X, ctrl, tau)
    wall = time.perf_counter() - t0
    return trajectory_until(setup, "c", t, X, ctrl, tau, ref, lam, wall, done)


def run_c_batch(setups: list[Setup], loop) -> list[Trajectory]:
    """Many runs through one built C loop (e.g. a Monte Carlo over seeds or starts): one C call each.

    Reference samples are computed once per distinct (reference, dt, horizon).
    Trajectories sharing them share the (read-only) ``ref`` array.
    """
    cache: dict[tuple, np.ndarray] = {}
    out = []
    for s in setups:
        key = (s.reference.name, s.reference.derivatives, s.dt, s.n_steps)
        if key not in cache:
            cache[key] = s.reference.ref(s.times())
        out.append(run_c(s, loop, ref=cache[key]))
    return out
