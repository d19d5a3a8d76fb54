"""`python -m validation.formal`: Frama-C/Eva proofs of the C API (both precisions), then libFuzzer with gcov coverage.

    python -m validation.formal [--precision both|double|float32] [--analysis both|any|domain|none]
                                [--libfuzzer-runs N] [--seed S] [--source DIR] [--out DIR] [--jobs J]

Prints, per precision and analysis, the alarm count, the ACSL assertions
proven, the statements Eva reached in ctl_step and in the law, the time and
the verdict; then libFuzzer's executions, rate, calls of ctl_step (inside the
domain, accepted) and the branch coverage of the API. An analysis is PROVEN
when it meets its line of ``validation.formal.eva.EXPECTED``: no alarm, every
property valid and as many as expected (Eva does not count a property in
code it finds dead), ctl_step's and the law's statement coverage at or above
their floors; otherwise the line names what fell short. Exit 0 if every
analysis is proven and libFuzzer found nothing; 1 otherwise; 2 on bad
arguments. --libfuzzer-runs 0 skips libFuzzer. Ctrl-C stops, reporting what
finished. The sweep of the float32 sin/cos helper the float32 proof rests on
is its own command, ``python -m validation.formal.sweep``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from codegen.paths import DEFAULT_OUT

from .eva import ANALYSES, EVA_OPTIONS, EXPECTED, EvaError, EvaResult, Expected, frama_c_version, run_eva
from .libfuzzer import branch_coverage, build_target, run_target

__all__ = ["main"]

PRECISIONS = {"double": "uuv_dsmc", "float32": "uuv_dsmc_f32"}
DEFAULT_RUNS = 1_000_000
MAX_RUNS = 10**12


def _runs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {MAX_RUNS}], got {text!r}") from None
    if not 0 <= n <= MAX_RUNS:
        raise argparse.ArgumentTypeError(f"must be in [0, {MAX_RUNS}], got {n}")
    return n


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in [1, 64], got {text!r}") from None
    if not 1 <= n <= 64:
        raise argparse.ArgumentTypeError(f"must be in [1, 64], got {n}")
    return n


def _seed(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in [1, 2^32 - 1], got {text!r}") from None
    if not 1 <= n < 2**32:
        raise argparse.ArgumentTypeError(f"must be in [1, 2^32 - 1], got {n}")
    return n


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m validation.formal", description=__doc__.splitlines()[0])
    ap.add_argument("--precision", choices=("both", *PRECISIONS), default="both")
    ap.add_argument("--analysis", choices=("both", *ANALYSES, "none"), default="both",
                    help="any: every input bit pattern and NULLs; domain: inputs in the stated domain, no NaN/Inf; "
                         "none: libFuzzer only")
    ap.add_argument("--libfuzzer-runs", type=_runs, default=DEFAULT_RUNS, metavar="N",
                    help=f"libFuzzer executions per precision (default {DEFAULT_RUNS:,}; 0 skips libFuzzer)")
    ap.add_argument("--seed", type=_seed, default=20150622, help="libFuzzer seed")
    ap.add_argument("--source", type=Path, default=DEFAULT_OUT, help="folder of the generated C (default: generated/)")
    ap.add_argument("--out", type=Path, default=None, help="keep logs, corpus and coverage here (default: a temp folder)")
    ap.add_argument("--jobs", type=_jobs, default=2, help="Frama-C analyses run at once (default 2)")
    return ap


def _check_source(ap: argparse.ArgumentParser, source: Path, prefixes: list[str]) -> None:
    for p in prefixes:
        for name in (f"{p}_api.c", f"{p}.c", f"{p}_eva.c"):
            if not (source / name).is_file():
                ap.error(f"--source {source}: {name} not found (run `python -m codegen.export`)")


def _eva_line(r: EvaResult) -> str:
    v, u, i = r.assertions
    verdict = "PROVEN" if r.proven else "NOT PROVEN: " + "; ".join(r.shortfalls())
    cover = ", ".join(f"{fn} {r.percent(fn):.1f} %" for fn, _ in EXPECTED.get((r.prefix, r.analysis), Expected((), ())).coverage)
    return (f"  {r.prefix:13s} {r.analysis:6s}  {r.alarms:3d} alarms  assertions {v} valid {u} unknown {i} invalid  "
            f"statements reached: {cover}  {r.seconds:6.1f} s  {verdict}")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    prefixes = list(PRECISIONS.values()) if args.precision == "both" else [PRECISIONS[args.precision]]
    analyses = {"both": list(ANALYSES), "none": []}.get(args.analysis, [args.analysis])
    _check_source(ap, args.source, prefixes)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="uuv_dsmc_formal_"))
    out.mkdir(parents=True, exist_ok=True)
    ok = True
    try:
        jobs = [(p, a) for p in prefixes for a in analyses]
        if jobs:
            print(f"== Frama-C/Eva: {frama_c_version()}; options {' '.join(EVA_OPTIONS)} ==")
        with ThreadPoolExecutor(args.jobs) as ex:
            futures = [ex.submit(run_eva, p, a, args.source) for p, a in jobs]
            for k, fut in enumerate(futures, 1):
                r = fut.result()
                (out / f"eva_{r.prefix}_{r.analysis}.log").write_text(r.log)
                print(f"[{k}/{len(jobs)}]" + _eva_line(r), flush=True)
                for line in r.alarm_lines()[:20]:
                    print(f"      {line}")
                ok &= r.proven
        if args.libfuzzer_runs:
            print(f"== libFuzzer: {args.libfuzzer_runs:,} executions per precision, seed {args.seed} ==")
            for p in prefixes:
                exe = build_target(p, args.source, out / "build")
                res = run_target(exe, p, args.libfuzzer_runs, args.seed, out / f"corpus_{p}")
                state = "clean" if res.clean else f"FAILED: {res.problem()}"
                calls, inside, accepted = res.counts
                print(f"  {p:13s} {res.runs:,} runs in {res.seconds:.1f} s ({res.rate:,.0f}/s): {calls:,} calls of "
                      f"ctl_step, {inside:,} inside the domain, {accepted:,} accepted steps  {state}", flush=True)  # fmt: skip
                (out / f"libfuzzer_{p}.log").write_text(res.log)
                ok &= res.clean and res.runs >= args.libfuzzer_runs
                for cov in branch_coverage(p, args.source, res.corpus, out / "build"):
                    print(f"    gcov {cov.file:20s} branches {cov.taken}/{cov.branches} taken ({cov.percent:.1f} %);"
                          f" never taken on lines {cov.never_taken_lines}")  # fmt: skip
    except KeyboardInterrupt:
        print("interrupted: the lines above are what finished", file=sys.stderr)
        return 1
    except (EvaError, OSError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"logs in {out}")
    done = [f"{len(jobs)} Eva analyses proven" if jobs else "no Eva analysis run"]
    done += ["libFuzzer clean"] if args.libfuzzer_runs else []
    print("RESULT: " + (", ".join(done) if ok else "FAILED (see above)"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
