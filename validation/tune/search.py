"""CMA-ES over the unit box of the gains: ask a generation, evaluate it as one batch, tell, save, repeat.

The evaluator is passed in (``evaluate_batch(configs) -> objective values``):
the command passes the campaign engine over the training set, the tests a
cheap deterministic function. After every finished generation the whole
search state (the pickled ``cma.CMAEvolutionStrategy``, whose sampler owns
its own seeded generator, the best point so far and the history) is written
to ``--out`` atomically, so an interrupted run continues from its last
finished generation with ``resume=True`` and ends exactly where an
uninterrupted run ends.

The start point (the configuration's own gains, the paper's by default) is
evaluated first as generation 0, so the result is never worse on the
training set than what the user brought.
"""

from __future__ import annotations

import csv
import math
import pickle
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import cma
import numpy as np

from symbolic import cli
from symbolic.config import Config

from .variables import Variable, decode, encode, gain_values

__all__ = [
    "STATE_FILE",
    "HISTORY_FILE",
    "EVALUATIONS_FILE",
    "EvaluateBatch",
    "Generation",
    "TuneResult",
    "ResumeError",
    "generations_for",
    "tune",
]

STATE_FILE = "cma_state.pkl"
HISTORY_FILE = "history.csv"
EVALUATIONS_FILE = "evaluations.csv"
_STATE_VERSION = 1

EvaluateBatch = Callable[[list[Config]], Sequence[float]]


class ResumeError(ValueError):
    """The state in --out cannot be continued with these arguments."""


class _Randn:
    """CMA-ES's normal sampler on a private, seeded generator: pickled with the strategy, so resuming is exact."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


@dataclass(frozen=True)
class Generation:
    """One finished generation: its objective values' summary and the best point so far."""

    index: int  # 0 = the start point alone
    evaluations: int  # cumulative
    best: float  # best J of this generation
    median: float
    sigma: float  # CMA-ES step size after the generation
    best_so_far: float
    wall_time: float  # [s] of this generation's evaluation
    gains: dict[str, float]  # of the best point so far


@dataclass
class TuneResult:
    best: Config
    best_value: float
    start_value: float
    history: list[Generation]
    finished: bool  # all generations of the budget done
    resumed_at: int | None = None  # generation the run continued from, if resumed
    wall_time: float = 0.0  # [s] spent in this call
    state: dict = field(default_factory=dict, repr=False)


def generations_for(budget: int, popsize: int) -> int:
    """Generations a budget of candidate evaluations buys: whole generations only, never above the budget,
    at least 1."""
    return max(1, budget // popsize)


def _atomic_write(path: Path, data: bytes) -> None:
    cli.write_bytes(path, data)


def _write_tables(out: Path, state: dict, variables: tuple[Variable, ...]) -> None:
    names = [v.name for v in variables]
    rows = [
        [g.index, g.evaluations, repr(g.best), repr(g.median), repr(g.sigma), repr(g.best_so_far), f"{g.wall_time:.3f}"]
        + [repr(g.gains[n]) for n in names]
        for g in state["history"]
    ]
    _write_csv(
        out / HISTORY_FILE,
        ["generation", "evaluations", "best", "median", "sigma", "best_so_far", "wall_s"]
        + [f"best_{n}" for n in names],
        rows,
    )
    _write_csv(out / EVALUATIONS_FILE, ["generation", "candidate", "objective"] + names, state["evaluated"])


def _write_csv(path: Path, head: list[str], rows: list[list]) -> None:
    with cli.replacing(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        w.writerows(rows)


def _fingerprint(
    base: Config, variables: tuple[Variable, ...], popsize: int, sigma0: float, seed: int, tag: str
) -> dict:
    return {"base": base, "variables": variables, "popsize": popsize, "sigma0": sigma0, "seed": seed, "tag": tag}


def _load_state(out: Path, fingerprint: dict) -> dict:
    path = out / STATE_FILE
    if not path.is_file():
        raise ResumeError(f"--resume: {path} does not exist (no finished generation to continue from)")
    try:
        state = pickle.loads(path.read_bytes())
    except Exception as exc:  # a truncated or foreign file
        raise ResumeError(f"--resume: {path} cannot be read ({exc})") from None
    if not isinstance(state, dict) or state.get("version") != _STATE_VERSION:
        raise ResumeError(f"--resume: {path} is not a tuner state of this version")
    for key, value in fingerprint.items():
        if state["fingerprint"].get(key) != value:
            raise ResumeError(
                f"--resume: the state in {out} was made with another {key} "
                f"({state['fingerprint'].get(key)!r}, now {value!r}); use a new --out or the same arguments"
            )
    return state


def _fmt_eta(seconds: float) -> str:
    return "-" if not math.isfinite(seconds) else f"{seconds / 60:.1f} min" if seconds >= 90 else f"{seconds:.0f} s"


def tune(
    base: Config,
    variables: tuple[Variable, ...],
    evaluate_batch: EvaluateBatch,
    budget: int,
    popsize: int,
    sigma0: float,
    seed: int,
    out: Path,
    resume: bool = False,
    progress: Callable[[str], None] | None = print,
    tag: str = "",
) -> TuneResult:
    """Minimise the objective over ``variables`` from ``base``'s gains; state and tables in ``out`` per generation.

    ``tag`` names what the evaluator measures (e.g. the spec and training set): a resume with another tag is refused.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fingerprint = _fingerprint(base, variables, popsize, sigma0, seed, tag)
    n_gen = generations_for(budget, popsize)
    t_call = time.perf_counter()
    say = progress or (lambda _s: None)

    def save(state: dict) -> None:
        _atomic_write(out / STATE_FILE, pickle.dumps(state))
        _write_tables(out, state, variables)

    resumed_at = None
    if resume:
        state = _load_state(out, fingerprint)
        resumed_at = state["history"][-1].index
        say(
            f"resuming after generation {resumed_at} ({state['history'][-1].evaluations} evaluations, "
            f"best J {state['best_value']:.4g})"
        )
    else:
        x0 = encode(base, variables)
        t0 = time.perf_counter()
        j0 = float(evaluate_batch([base])[0])
        es = cma.CMAEvolutionStrategy(
            list(x0),
            sigma0,
            {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed + 1, "randn": _Randn(seed), "verbose": -9},
        )
        start = Generation(0, 1, j0, j0, sigma0, j0, time.perf_counter() - t0, gain_values(base, variables))
        state = {
            "version": _STATE_VERSION,
            "fingerprint": fingerprint,
            "es": es,
            "best_config": base,
            "best_value": j0,
            "start_value": j0,
            "history": [start],
            "evaluated": [[0, 0, repr(j0)] + [repr(v) for v in gain_values(base, variables).values()]],
        }
        save(state)
        say(f"generation 0 (start point): J {j0:.4g} in {start.wall_time:.1f} s")

    es = state["es"]
    done_gen = state["history"][-1].index
    times = [g.wall_time for g in state["history"][1:]]
    while done_gen < n_gen:
        g = done_gen + 1
        t0 = time.perf_counter()
        xs = es.ask()
        configs = [decode(np.asarray(x), base, variables) for x in xs]
        values = [float(v) for v in evaluate_batch(configs)]
        if len(values) != len(configs):
            raise RuntimeError(f"the evaluator returned {len(values)} values for {len(configs)} candidates")
        # CMA-ES ranks; a non-finite J (should the evaluator produce one) ranks last
        finite = [v if math.isfinite(v) else 1e300 for v in values]
        es.tell(xs, finite)
        i = int(np.argmin(finite))
        if finite[i] < state["best_value"]:
            state["best_value"], state["best_config"] = finite[i], configs[i]
        wall = time.perf_counter() - t0
        best_cfg = state["best_config"]
        state["history"].append(
            Generation(
                g,
                state["history"][-1].evaluations + len(xs),
                min(finite),
                float(np.median(finite)),
                float(es.sigma),
                state["best_value"],
                wall,
                gain_values(best_cfg, variables),
            )
        )
        state["evaluated"] += [
            [g, k, repr(v)] + [repr(x) for x in gain_values(c, variables).values()]
            for k, (v, c) in enumerate(zip(values, configs))
        ]
        save(state)  # only now is the generation finished: Ctrl-C before this line loses only this generation
        done_gen = g
        times.append(wall)
        eta = (n_gen - g) * float(np.mean(times[-5:]))
        h = state["history"][-1]
        say(
            f"generation {g}/{n_gen}: {h.evaluations} evaluations, best J {h.best_so_far:.4g} "
            f"(this generation {h.best:.4g}, median {h.median:.4g}), sigma {h.sigma:.3f}, "
            f"{wall:.1f} s, ETA {_fmt_eta(eta)}"
        )
    return TuneResult(
        best=state["best_config"],
        best_value=state["best_value"],
        start_value=state["start_value"],
        history=list(state["history"]),
        finished=done_gen >= n_gen,
        resumed_at=resumed_at,
        wall_time=time.perf_counter() - t_call,
        state=state,
    )
