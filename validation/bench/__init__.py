"""The benchmark: how fast and how small the generated step is, next to what a user would use instead.

The command is `python -m validation.bench` (:mod:`.cli`, whose docstring says what one run measures).

Modules: ``cli`` (the command), ``run`` (run_bench: every group in table
order), ``impls`` (the C implementations and their agreement), ``c_timing``,
``instructions``, ``code_size``, ``op_counts``, ``python_rows``,
``loop_rows``, ``campaign_rows``, ``tooling`` (one group of rows each),
``report`` (Row, the table, targets, bench.md / bench.json), ``sizes``,
``toolchain``, ``sympy_peer`` and ``symforce_peer`` (the peers' code).

Top layer: may import every other package of :mod:`validation`.
"""

from __future__ import annotations

from .cli import DEFAULT_OUT, main
from .report import ROW_KEYS, Row, markdown
from .run import run_bench
from .toolchain import BENCH_FLAGS

__all__ = ["DEFAULT_OUT", "BENCH_FLAGS", "ROW_KEYS", "Row", "run_bench", "markdown", "main"]
