"""The checks of the FMU by fmpy: validation of the model description, simulate_fmu on an input table,
the closed loop against the C loop, and the FMU-state roll-back.

Each returns a small result record that the CLI prints and the tests assert on.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.config import Config
from validation.sim.closed_loop import ClosedLoop
from validation.sim.simulate import Setup, Trajectory, run_c

from .loop import ctrl_names, run_fmu
from .slave import INPUTS, FMI_OK, FmuController

__all__ = [
    "IMPORTERS",
    "LoopComparison",
    "validate",
    "input_table",
    "simulate_table",
    "compare_closed_loop",
    "rollback_reproduces",
]


def validate(fmu: Path) -> list[str]:
    """fmpy's problems with the FMU (model description schema and rules, binary present); [] if none."""
    from fmpy.validation import validate_fmu

    return list(validate_fmu(str(fmu)))


def input_table(traj: Trajectory) -> np.ndarray:
    """The FMU's inputs along ``traj`` as fmpy's structured input table (time, x, ..., yd_ddot)."""
    n = traj.completed
    table = np.zeros(n + 1, dtype=[("time", np.float64)] + [(name, np.float64) for name in INPUTS])
    table["time"] = traj.t
    for i, name in enumerate(INPUTS):
        table[name] = traj.X[:, i] if i < 6 else traj.ref[:, i - 6]
    return table


def simulate_table(fmu: Path, traj: Trajectory) -> np.ndarray:
    """fmpy.simulate_fmu fed the C loop's plant states and references: tau_u, tau_r, status per sample."""
    from fmpy import simulate_fmu

    dt = traj.setup.dt
    return simulate_fmu(
        str(fmu),
        stop_time=float(traj.t[-1]),
        step_size=dt,
        output_interval=dt,
        input=input_table(traj),
        output=["tau_u", "tau_r", "status"],
    )


@dataclass(frozen=True)
class LoopComparison:
    """The FMU loop against the C loop on one setup."""

    c: Trajectory
    fmu: Trajectory
    max_abs_diff: dict[str, float]  # X, ctrl, tau
    differing: dict[str, int]  # number of entries not bit-identical

    @property
    def identical(self) -> bool:
        return self.c.completed == self.fmu.completed and not any(self.differing.values())


def _bits_differ(a: np.ndarray, b: np.ndarray) -> int:
    """Entries whose float64 bit patterns differ (NaN == NaN, -0 != +0: the strictest equality)."""
    return int(np.count_nonzero(a.view(np.uint64) != b.view(np.uint64)))


IMPORTERS = ("fmpy", "ecos")


def compare_closed_loop(
    setup: Setup, fmu: Path, loop: ClosedLoop, importer: str = "fmpy", cfg: Config | None = None
) -> LoopComparison:
    """Run the C loop and the FMU loop (driven by ``importer``) on ``setup``; compare them sample by sample,
    bit by bit."""
    c = run_c(setup, loop)
    if importer == "fmpy":
        ctl = FmuController(fmu)
    elif importer == "ecos":
        from .ecos import EcosController

        ctl = EcosController(fmu, setup.dt)
    else:
        raise ValueError(f"importer {importer!r}: one of {', '.join(IMPORTERS)}")
    try:
        f = run_fmu(setup, ctl, loop, f"fmu via {importer}", cfg)
    finally:
        ctl.close()
    n = min(c.completed, f.completed)
    diff, differing = {}, {}
    for name in ("X", "ctrl", "tau"):
        a = np.ascontiguousarray(getattr(c, name)[: n + (name != "tau")])
        b = np.ascontiguousarray(getattr(f, name)[: n + (name != "tau")])
        diff[name] = float(np.max(np.abs(a - b))) if a.size else 0.0
        differing[name] = _bits_differ(a, b)
    return LoopComparison(c, f, diff, differing)


def rollback_reproduces(fmu: Path, traj: Trajectory, k_save: int, n_after: int, cfg: Config | None = None) -> bool:
    """Save the FMU state at sample ``k_save`` of ``traj``'s inputs, step ``n_after`` times, roll back
    (fmi2SetFMUstate, and again from a serialized copy), step again: True if outputs and state repeat exactly."""
    ctl = FmuController(fmu)
    names = ctrl_names(cfg or Config())
    try:
        ctl.initialize(float(traj.t[0]))
        dt = traj.setup.dt

        def step(k: int) -> list[float]:
            ctl.set_inputs(traj.X[k], traj.ref[k])
            if ctl.do_step(float(traj.t[k]), dt) != FMI_OK:
                raise RuntimeError(f"doStep at sample {k} was not fmi2OK")
            return ctl.tau() + ctl.real(*names) + [float(s) for s in ctl.integer("status", "state.steps")]

        for k in range(k_save):
            step(k)
        saved = ctl.get_state()
        blob = ctl.serialize(saved)
        first = [step(k) for k in range(k_save, k_save + n_after)]
        ctl.set_state(saved)
        again = [step(k) for k in range(k_save, k_save + n_after)]
        restored = ctl.deserialize(blob)
        ctl.set_state(restored)
        third = [step(k) for k in range(k_save, k_save + n_after)]
        ctl.free_state(saved)
        ctl.free_state(restored)
        as_bits = [np.array(x).view(np.uint64).tobytes() for x in (first, again, third)]
        return as_bits[0] == as_bits[1] == as_bits[2]
    finally:
        ctl.close()
