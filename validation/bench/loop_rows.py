"""The closed loop in C: its build, the recorded circle inputs, and the throughput rows (one run, a batch)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from symbolic.config import Config

from .impls import save_inputs
from .report import Row, median_min_max
from .sizes import Sizes


def build_loop(build: Path):
    """The closed loop in C (validation.sim.closed_loop) for the default configuration and the paper's plant."""
    from validation.sim.closed_loop import build_closed_loop
    from validation.sim.plant import PlantSpec

    cfg = Config()
    return build_closed_loop(cfg, PlantSpec.paper(cfg.vehicle), build_dir=build / "closed_loop")


def _circle_setup(duration: float | None):
    from validation.sim.references import circle
    from validation.sim.simulate import Setup

    return Setup.paper(circle(), Config(), dt=0.01, duration=duration)


def write_recorded_inputs(path: Path, n: int, loop):
    """The controller's inputs at the first ``n`` periods of the circle run, in order (realistic branch patterns)."""
    from validation.host.sampling import ControllerInputs
    from validation.sim.simulate import run_c

    tr = run_c(_circle_setup(n * 0.01), loop)
    if tr.completed < n:
        raise RuntimeError("the circle run stopped early")
    inp = ControllerInputs(tr.X[:n, :3], tr.X[:n, 3:], tr.ctrl[:n], tr.ref[:n], np.full((n, 1), tr.setup.dt))
    save_inputs(path, inp)
    return inp


def time_closed_loop(sz: Sizes, loop) -> dict:
    """Real-time factors of the circle run (per round) and of a batch of seeds, with what the rows derive from them."""
    from validation.sim.simulate import run_c, run_c_batch

    setup = _circle_setup(sz.loop_duration)
    run_c(setup, loop)  # warm-up
    single = []
    for _ in range(sz.loop_rounds):
        tr = run_c(setup, loop)
        if not tr.finished:
            raise RuntimeError("the circle run stopped early")
        single.append(tr.realtime_factor)
    setups = [setup.with_(seed=2015 + i) for i in range(sz.batch)]
    t0 = time.perf_counter()
    trs = run_c_batch(setups, loop)
    wall = time.perf_counter() - t0
    simulated = sum(t.completed * t.setup.dt for t in trs)
    return {
        "single": single,
        "n_steps": setup.n_steps,
        "horizon": setup.horizon,
        "batch_rtf": simulated / wall,
        "batch_wall": wall,
        "batch_steps": sum(t.completed for t in trs),
        "batch_loop_only_rtf": simulated / sum(t.wall_time for t in trs),
    }


def closed_loop_rows(cl: dict, sz: Sizes, ref_ns: float) -> list[Row]:
    """'closed loop (C)' from time_closed_loop; the ratio is the time per control period over our C double step."""
    med, lo, hi = median_min_max(cl["single"])
    per_period = cl["horizon"] / med / cl["n_steps"] * 1e9
    per_period_b = cl["batch_wall"] / cl["batch_steps"] * 1e9
    return [
        Row(
            "loop_single",
            "closed loop (C)",
            f"circle {cl['horizon']:g} s, dt 0.01 s, C controller + RK4 plant, one run",
            med,
            "sim s / wall s",
            lo,
            hi,
            per_period / ref_ns,
            note=f"{per_period:.0f} ns per control period; ratio = period / step time",
        ),
        Row(
            "loop_batch",
            "closed loop (C)",
            f"{sz.batch} circle runs (seeds) in a batch, end to end (run_c_batch)",
            cl["batch_rtf"],
            "sim s / wall s",
            ratio=per_period_b / ref_ns,
            note=f"{per_period_b:.0f} ns per period incl. noise draws and arrays; "
            f"loop alone {cl['batch_loop_only_rtf']:.3g}",
        ),
    ]
