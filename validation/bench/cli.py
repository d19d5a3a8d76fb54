"""The command `python -m validation.bench`: options, and writing bench.md / bench.json."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from validation.host.build import BuildError
from .report import markdown, write_report
from .run import run_bench
from .sizes import Sizes

DEFAULT_OUT = Path("out/bench")


def _parse(argv: list[str] | None) -> tuple[argparse.Namespace, Sizes]:
    """The options and the sizes they give; refuses --calls/--rounds < 1."""
    from . import __doc__ as overview  # the package docstring: its first line is the command's description

    ap = argparse.ArgumentParser(prog="python -m validation.bench", description=overview.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder for bench.md and bench.json (default: out/bench/)")
    ap.add_argument("--quick", action="store_true", help="small sizes, no prove (for the test; numbers are not meaningful)")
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
        print(f"error: {exc}", file=sys.stderr)
        return 2
    md = markdown(result, command)
    print()
    print(md)
    write_report(args.out, md, result, command)
    print(f"wrote {args.out / 'bench.md'}, {args.out / 'bench.json'}")
    return 0
