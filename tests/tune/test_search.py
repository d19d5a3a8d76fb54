"""CMA-ES loop on a cheap deterministic objective: it improves, saves per generation, and resumes exactly."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from symbolic.config import Config
from validation.tune.search import EVALUATIONS_FILE, HISTORY_FILE, STATE_FILE, ResumeError, generations_for, tune
from validation.tune.variables import active_variables, gain_values

pytestmark = pytest.mark.tune

VARIABLES = active_variables(Config())
#: a known optimum inside the ranges, away from the paper's gains
OPTIMUM = {
    "k1": 0.5,
    "k2": 2.0,
    "k3": 1.0,
    "c1": 3.0,
    "c2": 0.2,
    "ks1": 5.0,
    "ks2": 0.05,
    "ws1": 10.0,
    "ws2": 0.1,
    "gamma1": 2.0,
    "gamma2": 0.5,
    "gamma3": 3.0,
}


def log_distance(configs: list[Config]) -> list[float]:
    """Squared distance to OPTIMUM in log space: smooth, deterministic, minimum 0."""
    return [sum(math.log(v / OPTIMUM[k]) ** 2 for k, v in gain_values(c, VARIABLES).items()) for c in configs]


class Interrupt:
    """The evaluator, raising KeyboardInterrupt (as Ctrl-C would) at its ``at``-th call."""

    def __init__(self, at: int):
        self.at, self.calls = at, 0

    def __call__(self, configs):
        self.calls += 1
        if self.calls == self.at:
            raise KeyboardInterrupt
        return log_distance(configs)


def run(out, resume=False, evaluator=log_distance, budget=48, seed=5, **kw):
    return tune(
        Config(),
        VARIABLES,
        evaluator,
        budget=budget,
        popsize=8,
        sigma0=0.2,
        seed=seed,
        out=out,
        resume=resume,
        progress=None,
        **kw,
    )


def test_the_search_improves_on_the_start_and_writes_its_history(tmp_path):
    r = run(tmp_path, budget=160)
    assert r.finished and len(r.history) == 1 + generations_for(160, 8)
    assert r.start_value == log_distance([Config()])[0]
    assert r.best_value < 0.25 * r.start_value  # 20 generations of CMA-ES on a 9-12-d quadratic: far below the start
    assert r.best_value == pytest.approx(
        log_distance([r.best])[0], rel=1e-12
    )  # the value belongs to the config returned
    best = [g.best_so_far for g in r.history]
    assert all(b1 <= b0 for b0, b1 in zip(best, best[1:]))  # best so far never rises
    with (tmp_path / HISTORY_FILE).open() as fh:
        rows = list(csv.DictReader(fh))
    assert [int(x["generation"]) for x in rows] == list(range(len(r.history)))
    assert float(rows[-1]["best_so_far"]) == r.best_value


def test_budget_buys_whole_generations_only():
    assert generations_for(48, 8) == 6 and generations_for(50, 8) == 6 and generations_for(3, 8) == 1


def test_resume_after_an_interrupt_ends_where_an_uninterrupted_run_ends(tmp_path):
    whole = run(tmp_path / "whole")
    with pytest.raises(KeyboardInterrupt):
        run(tmp_path / "cut", evaluator=Interrupt(at=4))  # start point + 2 generations finished, the 3rd interrupted
    resumed = run(tmp_path / "cut", resume=True)
    assert resumed.resumed_at == 2
    assert resumed.best == whole.best and resumed.best_value == whole.best_value
    assert [g.best for g in resumed.history] == [g.best for g in whole.history]
    assert _without_wall(tmp_path / "cut" / HISTORY_FILE) == _without_wall(tmp_path / "whole" / HISTORY_FILE)
    assert (tmp_path / "cut" / EVALUATIONS_FILE).read_text() == (tmp_path / "whole" / EVALUATIONS_FILE).read_text()


def _without_wall(path):
    """The history table without its wall-clock column, the one thing a resumed run may differ in."""
    with path.open() as fh:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(fh)]


def test_resume_of_a_finished_run_evaluates_nothing(tmp_path):
    whole = run(tmp_path)
    again = run(tmp_path, resume=True, evaluator=Interrupt(at=1))  # any evaluation would raise
    assert again.best == whole.best and again.finished


def test_a_larger_budget_on_resume_continues_the_search(tmp_path):
    short = run(tmp_path / "a", budget=24)
    longer = run(tmp_path / "a", budget=48, resume=True)
    whole = run(tmp_path / "b", budget=48)
    assert len(short.history) == 4 and longer.best_value == whole.best_value


def test_resume_with_other_arguments_is_refused(tmp_path):
    run(tmp_path)
    with pytest.raises(ResumeError, match="seed"):
        run(tmp_path, resume=True, seed=6)
    with pytest.raises(ResumeError, match="tag"):
        run(tmp_path, resume=True, tag="other training set")
    with pytest.raises(ResumeError, match="does not exist"):
        run(tmp_path / "empty", resume=True)
    (tmp_path / STATE_FILE).write_bytes(b"garbage")
    with pytest.raises(ResumeError, match="cannot be read"):
        run(tmp_path, resume=True)


def test_a_non_finite_objective_ranks_last_and_does_not_stop_the_search(tmp_path):
    calls = {"n": 0}

    def half_nan(configs):
        calls["n"] += 1
        v = log_distance(configs)
        return v if calls["n"] == 1 else [math.nan if i % 2 else x for i, x in enumerate(v)]

    r = run(tmp_path, evaluator=half_nan)
    assert math.isfinite(r.best_value) and r.finished
    assert np.isfinite([g.best for g in r.history]).all()
