"""``--replay RUN_ID``: one run of a campaign alone, its Figs. 4-6 panels and its table row.

The run is drawn exactly as the campaign draws it and simulated by the same
engine, so its row equals the campaign table's row; the panels come from
:func:`validation.sim.analysis.analyse` and :func:`validation.sim.plots.plot_run`
(the code of ``validation.reproduce``). The panels evaluate the controller's
signals on the *true* state, so with measurement noise or delay they show
what the law would compute from perfect measurements; (f) shows the
controller's output, i.e. the actuator's input when a lag is drawn.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from codegen.functions import controller_functions
from validation.sim.analysis import analyse
from validation.sim.plots import plot_run
from validation.sim.simulate import Trajectory

from .controllers import Controller
from .engine import Simulated, simulate
from .spec import CampaignSpec, RunSpec

__all__ = ["trajectory_of", "replay_row", "replay"]


def trajectory_of(sim: Simulated) -> Trajectory:
    """The run as a :class:`validation.sim.simulate.Trajectory` (controller state recorded)."""
    res, k = sim.result, sim.result.completed
    return Trajectory(
        sim.setup,
        f"c-{sim.run.precision}",
        sim.t[: k + 1],
        res.X,
        res.ctrl,
        res.tau,
        sim.ref[: k + 1],
        sim.lam[:k],
        sim.wall_time,
        k,
    )


def replay_row(run: RunSpec) -> tuple[dict[str, Any], Simulated]:
    """The table row of ``run`` (columns and metrics) and its simulation, with the controller state recorded."""
    sim = simulate(run, record_ctrl=True)
    return {**run.columns(), **sim.metrics}, sim


def _title(run: RunSpec, row: dict[str, Any]) -> str:
    return (
        f"campaign run {run.run_id} (seed {run.seed}): {run.scenario}, {run.controller.options.variant} law, "
        f"{run.precision} C, dt = {run.dt:g} s, start {run.along:+.1f} m along, {run.cross:+.1f} m cross, "
        f"{run.heading:+.2f} rad\n"
        f"disturbance x{run.disturbance_scale:.2f}, noise x{run.noise_scale:g}, delay {run.delay}, "
        f"lag {run.lag:.3f} s; e RMS last 1/4 {row['e_rms_last_quarter']:.3g} m, converged {row['converged']}, "
        f"reversed {row['reversed']}" + ("" if row["finite"] else f", BLEW UP at t = {row['t_stop']:.2f} s")
    )


def replay(spec: CampaignSpec, run_id: int, out: Path, controller: Controller | None = None) -> int:
    """Write ``replay_<id>.png`` and ``replay_<id>.json`` (the row) into ``out``; prints the row's headline.

    ``controller`` (a --config): the run with that controller, as the campaign runs it; None: the default one.
    """
    from .controllers import DEFAULT_NAME, load_controller

    controller = controller or load_controller(DEFAULT_NAME)
    run = controller.apply(spec.draw(run_id, spec.seed))
    row, sim = replay_row(run)
    cols = controller.columns()
    row = {"controller": cols.pop("controller"), **row, **cols}  # the table's row: its columns in its order
    traj = trajectory_of(sim)
    json_path = Path(out) / f"replay_{run_id}.json"
    json_path.write_text(
        json.dumps({k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}, indent=1)
    )
    print(f"wrote {json_path}")
    if traj.completed == 0:
        print("warning: the run blew up at its first step: nothing to plot", file=sys.stderr)
        return 0
    fns = {f.name(): f for f in controller_functions(run.controller)}
    png = plot_run(
        analyse(traj, fns["uuv_dsmc_rhs"], run.controller), Path(out) / f"replay_{run_id}.png", _title(run, row)
    )
    print(f"wrote {png}")
    return 0
