"""`python -m validation.bench`: how fast and how small the generated step is, next to what a user would use instead.

    python -m validation.bench [--out DIR] [--quick] [--calls N] [--rounds R] [--no-prove]

One run measures, for the controller step of the default law, and reports as
ratios to our compiled C double step (shared machines drift; ratios within
one run hold):

- our C from generated/ (double, float32), and our C for the law without
  guards (emitted into the build folder), in a tight C loop
  (csrc/bench_driver.c, one executable per implementation, same flags);
- the peer code generators, on the law without guards, same driver, same
  flags, each checked to compute our numbers before it is timed: SymPy's cse
  + C99 printer on the SymPy form of the law (:mod:`.sympy_peer`), and
  SymForce's Codegen + CppConfig on the law over a SymForce backend
  (:mod:`.symforce_peer`; C++ over Eigen behind an extern "C" wrapper; n/a
  when SymForce is not installed);
- what a Python user would otherwise do: a plain numpy evaluation per call
  and vectorised, and the CasADi Function called from Python;
- operation counts (CasADi instructions, SymPy count_ops after cse),
  instructions per call on the host (callgrind) and on the Cortex-M4F (from
  validation.pil's QEMU run when it is there), code size of the step on both,
  the libm pow calls left in the SymForce peer;
- estimated cycles of the float32 ctl_step on the Cortex-M4F: the Cortex-M4
  TRM's timings over QEMU's instruction trace (:mod:`validation.target.trace`);
- closed-loop throughput (600 s circle, dt 0.01 s; one run and a batch), and
  runs per second of the robustness campaign: its C loop alone, in-process,
  on Dask with 1 and 2 workers (:mod:`.campaign_rows`);
- the time of `python -m symbolic.prove` and `python -m codegen.export`.

Timings of the C rows are interleaved: each round runs every driver once
(after one warm-up repeat in the same process), so drift on a shared machine
hits all implementations alike; the table gives the median over rounds and
the min and max. Writes bench.md and bench.json into --out (default
out/bench/); never writes into generated/.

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
