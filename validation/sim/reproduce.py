"""`python -m validation.reproduce`: the paper's three scenarios (section 4, Figs. 4-6), compiled C in the loop.

Per scenario and start: the closed loop in C (generated controller + emitted
RK4 plant, engine (a)) and, as independent cross-check, the same loop in
Python with the CasADi controller (engine (b)); their largest difference is
reported. Writes one PNG per run with the panels of Figs. 4-6 and the metrics
table (metrics.md, metrics.csv) into --out; prints one progress line per run.

    python -m validation.reproduce [--scenario NAME ...] [--dt S] [--variant paper|corrected]
                                   [--heading RAD ...] [--seed N] [--out DIR] [--no-crosscheck]
                                   [--plant builtin|MODULE:FACTORY|FILE.fmu]

``--plant`` runs the scenarios on an external plant (docs/plants.md) in the
campaign's C loop (the controller through its C API, double precision): the
plant as given (its nominal parameters and its own environment; the
disturbance (45) and the 10 % heavier plant are the built-in model's), with
no cross-check (engine (b) integrates model (1)).
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from codegen.functions import controller_functions
from symbolic import cli
from symbolic.config import Config

from .analysis import RunSignals, analyse
from validation.host.build import BuildError
from .campaign_loop import CampaignLoop, build_campaign_loop
from .closed_loop import ClosedLoop, build_closed_loop, controller_source_dir
from .metrics import EngineDifference, Metrics, compute_metrics, engine_difference, markdown_table, write_csv
from .plots import plot_run
from .references import REFERENCES, get_reference
from .plants.bind import bind_plant
from .plants.protocol import PlantError
from .plants.ref import PlantRef, parse_plant, parameter_values
from .simulate import InitialOffset, Setup, Trajectory, casadi_step, run_c, run_python

__all__ = ["DEFAULT_OUT", "DEFAULT_HEADINGS", "ScenarioRun", "run_scenario", "run_scenario_on", "main"]

DEFAULT_OUT = Path("out/reproduce")
#: Initial heading offsets psi(0) - psi_d(0) [rad]. The first, -0.3 (turned
#: toward the path, the vehicle starting 10 m to its left), is the start of
#: the figures; +0.3 (turned away) is run as well because on the sinusoid it
#: crosses the singularity cos(psi_e) = 0 of rd (26) and ends up tracking in
#: reverse: a property of the law a reader of the table should see.
DEFAULT_HEADINGS = (-0.3, 0.3)


@dataclass
class ScenarioRun:
    """One scenario from one start: both engines' trajectories, signals, metrics, agreement."""

    name: str
    setup: Setup
    c: Trajectory
    casadi: Trajectory | None
    signals: RunSignals
    metrics: Metrics
    difference: EngineDifference | None
    thrust: "np.ndarray | None" = None  # (k, 2) what an external plant's actuators delivered (None: not reported)


#: Shortest control period --dt accepts [s]: the longest scenario (the
#: sinusoid, 800 s) then has 800,000 periods. Every period's state, input,
#: noise and analysed signals are kept (about 1.2 kB): the default six runs at
#: dt = 1e-3 s peak at about 4 GB and take about 4 minutes with the
#: cross-check; one run at 1e-4 s alone would need more than 9 GB.
DT_MIN = 1e-3
#: Most RK4 steps per control period --substeps accepts.
MAX_SUBSTEPS = 100


def start_label(offset: InitialOffset) -> str:
    return f"{offset.behind:g} m behind, {offset.left:g} m left, {offset.heading:+.2f} rad"


def run_scenario(
    name: str,
    cfg: Config,
    loop: ClosedLoop,
    rhs: ca.Function,
    step: ca.Function | None,
    **setup_kw,
) -> ScenarioRun:
    """Run reference ``name`` with the C loop and, if ``step`` is given, the CasADi loop; analyse the C run."""
    setup = Setup.paper(get_reference(name), cfg, **setup_kw)
    c = run_c(setup, loop)
    py = run_python(setup, casadi_step(step), "casadi") if step is not None else None
    sig = analyse(c, rhs, cfg)
    m = compute_metrics(c, name, start_label(setup.offset))
    diff = engine_difference(c, py) if py is not None else None
    return ScenarioRun(name, setup, c, py, sig, m, diff)


def run_scenario_on(
    name: str, cfg: Config, loop: CampaignLoop, plant: PlantRef, rhs: ca.Function, **setup_kw
) -> ScenarioRun:
    """Run reference ``name`` on the external ``plant`` (nominal parameters) in the campaign's C loop: the double C
    API, no noise, delay or lag; analyse it like :func:`run_scenario` (no cross-check)."""
    setup = Setup.paper(get_reference(name), cfg, **setup_kw)
    bound = bind_plant(plant)
    bound.configure(parameter_values(plant, {}, {}))
    t = setup.times()
    ref = setup.reference.ref(t)
    x0 = np.array(setup.offset.plant_state(setup.reference), dtype=float)
    p = np.zeros(16)  # the built-in plant's vector: unused by an external plant
    t0 = time.perf_counter()
    try:
        res = loop.run("double", setup.dt, t, ref, None, x0, p, record_ctrl=True, plant=bound.interface)
    except RuntimeError:
        raise bound.failure() from None
    wall = time.perf_counter() - t0
    k = res.completed
    traj = Trajectory(
        setup, "c-external", t[: k + 1], res.X, res.ctrl, res.tau, ref[: k + 1], np.zeros((k, 3)), wall, k
    )
    thrust = res.thrust if plant.thrust else None
    return ScenarioRun(
        name,
        setup,
        traj,
        None,
        analyse(traj, rhs, cfg),
        compute_metrics(traj, name, start_label(setup.offset)),
        None,
        thrust,
    )


def _figure_name(name: str, heading: float, primary: bool) -> str:
    return f"{name}.png" if primary else f"{name}_heading{heading:+.2f}.png"


def _title(run: ScenarioRun, cfg: Config, plant: PlantRef | None = None) -> str:
    s = run.setup
    status = "" if run.c.finished else f"  STOPPED at t = {run.c.t[-1]:.2f} s (non-finite value)"
    where = (
        f"plant +10 %, disturbances (45) seed {s.seed}"
        if plant is None or plant.builtin
        else f"plant {plant.label} (as given)"
    )
    return (
        f"{s.reference.description}\nstart {start_label(s.offset)} from the reference, dt = {s.dt:g} s, "
        f"variant '{cfg.options.variant}', switching '{cfg.options.switching}', {where}; "
        f"compiled C controller in the loop{status}"
    )


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.reproduce", __doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", choices=list(REFERENCES), help="scenario (repeatable; default: all)")
    ap.add_argument(
        "--dt",
        type=float,
        default=0.01,
        help=f"control period [s], {DT_MIN:g} to options.dt_max (1 s by default; default 0.01)",
    )
    cli.add_config_arguments(ap)
    ap.add_argument(
        "--heading",
        type=float,
        action="append",
        default=None,
        help="initial heading offset psi(0) - psi_d(0) [rad] (repeatable; default: -0.3 and +0.3; "
        "the first is the start of <scenario>.png)",
    )
    ap.add_argument("--behind", type=float, default=15.0, help="initial offset behind the reference start [m]")
    ap.add_argument("--left", type=float, default=10.0, help="initial offset left of the reference start [m]")
    ap.add_argument("--seed", type=int, default=2015, help="seed of the disturbance noise, >= 0 (default 2015)")
    ap.add_argument(
        "--substeps", type=int, default=1, help=f"RK4 steps per control period, 1 to {MAX_SUBSTEPS} (default 1)"
    )
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    ap.add_argument("--no-crosscheck", action="store_true", help="skip the Python/CasADi engine")
    ap.add_argument(
        "--plant",
        default=None,
        metavar="builtin|MODULE:FACTORY|FILE.fmu",
        help="run on an external plant instead of the built-in model (1) (a Python plant or a plant FMU, "
        "docs/plants.md); no cross-check then",
    )
    args = ap.parse_args(argv)
    # Arguments are checked before anything is built; --dt after the configuration, which holds dt_max.
    if not 1 <= args.substeps <= MAX_SUBSTEPS:
        ap.error(f"--substeps {args.substeps}: must be in [1, {MAX_SUBSTEPS}] (RK4 steps per control period)")
    for flag, values in (("--heading", args.heading or ()), ("--behind", (args.behind,)), ("--left", (args.left,))):
        for v in values:
            if not math.isfinite(v):
                ap.error(f"{flag} {v}: must be a finite number ({'rad' if flag == '--heading' else 'm'})")
    if args.seed < 0:
        ap.error(f"--seed {args.seed}: must be >= 0 (numpy seeds are non-negative integers)")
    names = args.scenario or list(REFERENCES)
    headings = args.heading or list(DEFAULT_HEADINGS)

    cfg = cli.configuration(args)
    try:
        plant = parse_plant(args.plant)
    except PlantError as exc:
        raise cli.UsageError(str(exc)) from None
    dt_max = cfg.options.dt_max
    if not (math.isfinite(args.dt) and DT_MIN <= args.dt <= dt_max):
        horizon = max(get_reference(n).duration for n in names)
        ap.error(
            f"--dt {args.dt}: must be in [{DT_MIN:g}, {dt_max:g}] s (the C API refuses a period above "
            f"options.dt_max = {dt_max:g} s; the lower bound keeps a {horizon:g} s run at "
            f"{horizon / DT_MIN:,.0f} control periods or fewer)"
        )
    out = args.out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cli.UsageError(f"--out {out}: cannot write ({exc.strerror or exc})") from None
    # by name: the list may grow (e.g. a status function) without changing these two
    fns = {f.name(): f for f in controller_functions(cfg)}
    rhs, step = fns["uuv_dsmc_rhs"], fns["uuv_dsmc_step"]

    runs: list[ScenarioRun] = []
    total = len(names) * len(headings)
    with tempfile.TemporaryDirectory(prefix="uuv_reproduce_") as build:
        try:
            t0 = time.perf_counter()
            if plant.builtin:
                probe = Setup.paper(get_reference(names[0]), cfg, substeps=args.substeps)
                loop = build_closed_loop(cfg, probe.plant, args.substeps, Path(build))
                print(f"built the C closed loop in {time.perf_counter() - t0:.2f} s")
            else:
                ext_loop = build_campaign_loop(controller_source_dir(cfg, Path(build)), Path(build) / "campaign")
                print(f"built the C loop for the external plant {plant.label} in {time.perf_counter() - t0:.2f} s")
        except BuildError as exc:
            raise cli.UsageError(str(exc)) from None
        i = 0
        for name in names:
            for j, h in enumerate(headings):
                i += 1
                offset = InitialOffset(args.behind, args.left, h)
                if plant.builtin:
                    run = run_scenario(
                        name,
                        cfg,
                        loop,
                        rhs,
                        None if args.no_crosscheck else step,
                        dt=args.dt,
                        offset=offset,
                        seed=args.seed,
                        substeps=args.substeps,
                    )
                else:
                    run = run_scenario_on(name, cfg, ext_loop, plant, rhs, dt=args.dt, offset=offset, seed=args.seed)
                png = plot_run(run.signals, out / _figure_name(name, h, j == 0), _title(run, cfg, plant))
                runs.append(run)
                m, c = run.metrics, run.c
                line = (
                    f"[{i}/{total}] {name:9s} {start_label(offset)}: C {c.wall_time:.3f} s "
                    f"({c.realtime_factor:,.0f}x real time)"
                )
                if run.casadi is not None:
                    line += f", CasADi {run.casadi.wall_time:.2f} s, max |dp| C-CasADi {run.difference.position:.1e} m"
                line += f"; e RMS last 1/4 {m.e_rms_last_quarter:.3f} m" + ("" if c.finished else "; STOPPED")
                line += ("; REVERSE" if m.reverse else "") + f" -> {png}"
                print(line, flush=True)

    extra = [
        {
            "C wall [s]": f"{r.c.wall_time:.3f}",
            "CasADi wall [s]": f"{r.casadi.wall_time:.2f}" if r.casadi else "-",
            "max dp C-CasADi [m]": f"{r.difference.position:.1e}" if r.difference else "-",
            **(
                {
                    "peak thrust delivered [N, N m]": f"{np.max(np.abs(r.thrust[:, 0])):.1f}, "
                    f"{np.max(np.abs(r.thrust[:, 1])):.1f}"
                }
                if r.thrust is not None and len(r.thrust)
                else {}
            ),
        }
        for r in runs
    ]
    md = cli.write_text(
        out / "metrics.md",
        f"Control period dt = {args.dt:g} s, variant '{cfg.options.variant}', seed {args.seed}; "
        + (
            "metrics of the C closed loop (engine (a)).\n\n"
            if plant.builtin
            else f"plant `{plant.label}` ({plant.identity}), as given, in the campaign's C loop (no cross-check).\n\n"
        )
        + markdown_table([r.metrics for r in runs], extra),
    )
    write_csv([r.metrics for r in runs], out / "metrics.csv", extra)
    print(f"wrote {md} and {out / 'metrics.csv'}")
    stopped = [r.name for r in runs if not r.c.finished]
    if stopped:
        print(f"warning: runs stopped early at a non-finite value: {', '.join(stopped)}", file=sys.stderr)
    return cli.Exit.OK
