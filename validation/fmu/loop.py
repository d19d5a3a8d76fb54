"""The paper's closed loop with the FMU as the controller: fmpy steps the FMU, our plant moves the vehicle.

Same C, same steps as :func:`validation.sim.simulate.run_c`: the plant is
``uuv_plant_step`` from the very library the C loop runs (called through
ctypes, one control period of RK4 with tau and the noise held), the
reference samples and the noise are the setup's, and at each sample t_k the
master (a Gauss-Seidel co-simulation, controller first) sets the FMU's
inputs to X[k] and ref[k], calls doStep(t_k, dt) and holds the resulting tau
on the plant over [t_k, t_k + dt], which is the C loop's timing.
"""

from __future__ import annotations

import ctypes
import time

import numpy as np

from symbolic.config import Config
from symbolic.signals import controller_state
from validation.host.sil import CompiledFunction
from validation.sim.closed_loop import ClosedLoop
from validation.sim.simulate import Setup, Trajectory, trajectory_until

from .slave import FMI_OK

__all__ = ["CTRL_NAMES", "ctrl_names", "plant_function", "run_fmu"]

CTRL_NAMES = ("state.ctrl.tau_u", "state.ctrl.tau_r", "state.ctrl.F1_hat", "state.ctrl.F2_hat", "state.ctrl.F3_hat")


def ctrl_names(cfg: Config) -> tuple[str, ...]:
    """The FMU's variables of the whole controller state of ``cfg`` (``state.ctrl.<entry>``), in its order."""
    return tuple(f"state.ctrl.{n}" for n in controller_state(cfg))


def plant_function(loop: ClosedLoop) -> CompiledFunction:
    """``uuv_plant_step(x[6], tau[2], lam[3], t, dt) -> x_next[6]`` from the C loop's own library."""
    return CompiledFunction(ctypes.CDLL(str(loop.library)), "uuv_plant_step", (6, 2, 3, 1, 1), (6,))


def run_fmu(setup: Setup, ctl, loop: ClosedLoop, engine: str = "fmu", cfg: Config | None = None) -> Trajectory:
    """The closed loop with ``ctl`` (instantiated, not initialised) as the controller.

    ``ctl``: an importer's handle on the FMU with initialize, set_inputs,
    do_step, tau and real (:class:`validation.fmu.slave.FmuController` for
    fmpy, :class:`validation.fmu.ecos.EcosController` for Ecos).

    Stops early, as the C loop does, at the first step whose controller
    state or plant state is not finite, or whose doStep is not fmi2OK.
    """
    if loop.plant != setup.plant or loop.substeps != setup.substeps:
        raise ValueError("the C loop was built for another plant or number of substeps than this setup")
    plant = plant_function(loop)
    t = setup.times()
    ref = setup.reference.ref(t)
    lam = setup.noise()
    n = setup.n_steps
    names = ctrl_names(cfg or Config())
    if len(names) != loop.n_ctrl:
        raise ValueError(f"the C loop holds {loop.n_ctrl} controller state entries, the configuration {len(names)}")
    X, ctrl, tau = np.full((n + 1, 6), np.nan), np.full((n + 1, len(names)), np.nan), np.full((n, 2), np.nan)
    X[0] = setup.offset.plant_state(setup.reference)
    ctl.initialize(float(t[0]))
    ctrl[0] = ctl.real(*names)
    dt = np.array([setup.dt])
    done = n
    t0 = time.perf_counter()
    for k in range(n):
        ctl.set_inputs(X[k], ref[k])
        if ctl.do_step(float(t[k]), setup.dt) != FMI_OK:
            done = k
            break
        ctrl[k + 1] = ctl.real(*names)
        tau[k] = ctl.tau()
        if not np.all(np.isfinite(ctrl[k + 1])):
            done = k
            break
        (X[k + 1],) = plant(X[k], tau[k], lam[k], t[k : k + 1], dt)
        if not np.all(np.isfinite(X[k + 1])):
            done = k
            break
    wall = time.perf_counter() - t0
    return trajectory_until(setup, engine, t, X, ctrl, tau, ref, lam, wall, done)
