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

This module: the options, and writing bench.md / bench.json.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from symbolic import cli
from validation.host.build import BuildError
from .report import markdown, write_report
from .run import run_bench
from .sizes import Sizes

DEFAULT_OUT = Path("out/bench")


def _parse(argv: list[str] | None) -> tuple[argparse.Namespace, Sizes]:
    """The options and the sizes they give; refuses --calls/--rounds < 1."""
    ap = cli.parser("python -m validation.bench", __doc__.splitlines()[0])
    ap.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help="folder for bench.md and bench.json (default: out/bench/)"
    )
    ap.add_argument(
        "--quick", action="store_true", help="small sizes, no prove (for the test; numbers are not meaningful)"
    )
    ap.add_argument("--calls", type=int, default=None, help="calls per repeat of each C driver")
    ap.add_argument("--rounds", type=int, default=None, help="interleaved repeats of the C drivers")
    ap.add_argument("--no-prove", action="store_true", help="do not time python -m symbolic.prove")
    ap.add_argument("--build", type=Path, default=None, help="build folder (default: a temporary one)")
    args = ap.parse_args(argv)
    sz = Sizes.quick() if args.quick else Sizes()
    for flag in ("calls", "rounds"):
        value = getattr(args, flag)
        if value is not None and value < 1:
            ap.error(f"--{flag} = {value}: must be >= 1")
        if value is not None:
            setattr(sz, flag, value)
    if args.no_prove:
        sz.prove = False
    return args, sz


@cli.command
def main(argv: list[str] | None = None) -> int:
    args, sz = _parse(argv)
    command = "python -m validation.bench" + "".join(f" {a}" for a in (argv if argv is not None else sys.argv[1:]))
    try:
        if args.build is not None:
            result = run_bench(sz, args.build)
        else:
            with tempfile.TemporaryDirectory(prefix="uuv_bench_") as tmp:
                result = run_bench(sz, Path(tmp))
    except BuildError as exc:
        raise cli.UsageError(str(exc)) from None
    md = markdown(result, command)
    print()
    print(md)
    try:
        write_report(args.out, md, result, command)
    except OSError as exc:
        raise cli.UsageError(f"--out {args.out}: cannot write ({exc.strerror or exc})") from None
    print(f"wrote {args.out / 'bench.md'}, {args.out / 'bench.json'}")
    return cli.Exit.OK
