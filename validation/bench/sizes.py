"""How much each row measures: calls, rounds, rows; the full run and --quick."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Sizes:
    n_rows: int = 4096  # ring of random inputs
    calls: int = 200_000  # per repeat of a C driver
    rounds: int = 15  # interleaved repeats of the C drivers
    py_calls: int = 2000  # per repeat of a per-call Python row
    py_rounds: int = 5
    vec_rows: int = 100_000  # vectorised rows
    grind_calls: int = 2000
    batch: int = 100
    loop_rounds: int = 5
    loop_duration: float | None = None  # None: the circle's 600 s
    campaign_runs: int = 96  # runs of the default campaign spec per campaign row
    cycle_rows: int | None = None  # recorded rows traced for the M4F cycle estimate (None: all 1,500)
    prove: bool = True

    @classmethod
    def quick(cls) -> "Sizes":
        return cls(
            n_rows=256,
            calls=5000,
            rounds=3,
            py_calls=100,
            py_rounds=2,
            vec_rows=2000,
            grind_calls=200,
            batch=3,
            loop_rounds=1,
            loop_duration=20.0,
            cycle_rows=100,
            campaign_runs=8,
            prove=False,
        )
