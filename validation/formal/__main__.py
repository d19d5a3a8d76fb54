"""`python -m validation.formal`: Frama-C/Eva proofs of the C API (both precisions), then libFuzzer with gcov coverage.

    python -m validation.formal [--precision both|double|float32] [--analysis both|any|domain|none]
                                [--libfuzzer-runs N] [--seed S] [--generated DIR | --config FILE.toml]
                                [--out DIR] [--jobs J]

Prints, per precision and analysis, the alarm count, the ACSL assertions
proven, the statements Eva reached in ctl_step and in the law, the time and
the verdict; then libFuzzer's executions, rate, calls of ctl_step (inside the
domain, accepted) and the branch coverage of the API. An analysis is PROVEN
when it meets its line of ``validation.formal.eva.EXPECTED``: no alarm, every
property valid and as many as expected (Eva does not count a property in
code it finds dead), ctl_step's and the law's statement coverage at or above
their floors; otherwise the line names what fell short. Exit 0 if every
analysis is proven and libFuzzer found nothing; 1 otherwise; 2 on bad
arguments; 130 on Ctrl-C, which stops, reporting what finished.
--libfuzzer-runs 0 skips libFuzzer. ``--config FILE.toml`` exports that
configuration (e.g. ``[options] forward = true``, ``delay_steps = 2``) into
``--out``/generated and analyses it; the drivers are rendered from its state.
The sweep of the float32 sin/cos helper
the float32 proof rests on is its own command, ``python -m validation.formal.sweep``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from codegen.export import source_folder
from codegen.paths import DEFAULT_OUT
from codegen.precision import NAMES, by_name, by_prefix
from symbolic import cli

from .eva import ANALYSES, EVA_OPTIONS, EvaError, EvaResult, Expected, code_shape, frama_c_version, run_eva
from .libfuzzer import branch_coverage, build_target, run_target

__all__ = ["main"]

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
    ap = cli.parser("python -m validation.formal", __doc__.splitlines()[0])
    ap.add_argument("--precision", choices=("both", *NAMES), default="both")
    ap.add_argument(
        "--analysis",
        choices=("both", *ANALYSES, "none"),
        default="both",
        help="any: every input bit pattern and NULLs; domain: inputs in the stated domain, no NaN/Inf; "
        "none: libFuzzer only",
    )
    ap.add_argument(
        "--libfuzzer-runs",
        type=_runs,
        default=DEFAULT_RUNS,
        metavar="N",
        help=f"libFuzzer executions per precision (default {DEFAULT_RUNS:,}; 0 skips libFuzzer)",
    )
    ap.add_argument("--seed", type=_seed, default=20150622, help="libFuzzer seed")
    cli.add_generated_argument(ap, DEFAULT_OUT, "the generated C to analyse")
    cli.add_config_arguments(
        ap, help="configuration to export and analyse instead of --generated (default: the paper's)"
    )
    ap.add_argument(
        "--out", type=Path, default=None, help="keep logs, corpus and coverage here (default: a temp folder)"
    )
    ap.add_argument("--jobs", type=_jobs, default=2, help="Frama-C analyses run at once (default 2)")
    return ap


def _check_source(ap: argparse.ArgumentParser, source: Path, prefixes: list[str]) -> None:
    cli.generated_folder(
        source, [name for p in map(by_prefix, prefixes) for name in (p.api_source, p.source, p.eva_driver)], ap
    )


@contextmanager
def _cancelled_on_exit(ex: ThreadPoolExecutor) -> Iterator[None]:
    """On Ctrl-C or an error, the analyses not started yet are dropped (the executor's exit would start them)."""
    try:
        yield
    except BaseException:
        ex.shutdown(wait=False, cancel_futures=True)
        raise


def _eva_line(r: EvaResult) -> str:
    v, u, i = r.assertions
    verdict = "PROVEN" if r.proven else "NOT PROVEN: " + "; ".join(r.shortfalls())
    cover = ", ".join(f"{fn} {r.percent(fn):.1f} %" for fn, _ in (r.expected or Expected((), ())).coverage)
    return (
        f"  {r.prefix:13s} {r.analysis:6s}  {r.alarms:3d} alarms  assertions {v} valid {u} unknown {i} invalid  "
        f"statements reached: {cover}  {r.seconds:6.1f} s  {verdict}"
    )


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    prefixes = [by_name(n).prefix for n in (NAMES if args.precision == "both" else [args.precision])]
    analyses = {"both": list(ANALYSES), "none": []}.get(args.analysis, [args.analysis])
    cfg = cli.configuration(args)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="uuv_dsmc_formal_"))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cli.UsageError(f"--out {out}: cannot write ({exc.strerror or exc})") from None
    args.generated = source_folder(cfg, args.generated, DEFAULT_OUT, out / "generated")
    _check_source(ap, args.generated, prefixes)
    ok = True
    try:
        jobs = [(p, a) for p in prefixes for a in analyses]
        if jobs:
            print(
                f"== Frama-C/Eva: {frama_c_version()}; options {' '.join(EVA_OPTIONS)}; C of shape "
                f"'{code_shape(cfg)}' =="
            )
        with ThreadPoolExecutor(args.jobs) as ex, _cancelled_on_exit(ex):
            futures = [ex.submit(run_eva, p, a, args.generated, shape=code_shape(cfg)) for p, a in jobs]
            for k, fut in enumerate(futures, 1):
                r = fut.result()
                cli.write_text(out / f"eva_{r.prefix}_{r.analysis}.log", r.log)
                print(f"[{k}/{len(jobs)}]" + _eva_line(r), flush=True)
                for line in r.alarm_lines()[:20]:
                    print(f"      {line}")
                ok &= r.proven
        if args.libfuzzer_runs:
            print(f"== libFuzzer: {args.libfuzzer_runs:,} executions per precision, seed {args.seed} ==")
            for p in prefixes:
                exe = build_target(p, args.generated, out / "build", cfg)
                res = run_target(exe, p, args.libfuzzer_runs, args.seed, out / f"corpus_{p}", cfg=cfg)
                state = "clean" if res.clean else f"FAILED: {res.problem()}"
                calls, inside, accepted = res.counts
                print(
                    f"  {p:13s} {res.runs:,} runs in {res.seconds:.1f} s ({res.rate:,.0f}/s): {calls:,} calls of "
                    f"ctl_step, {inside:,} inside the domain, {accepted:,} accepted steps  {state}",
                    flush=True,
                )
                cli.write_text(out / f"libfuzzer_{p}.log", res.log)
                ok &= res.clean and res.runs >= args.libfuzzer_runs
                for cov in branch_coverage(p, args.generated, res.corpus, out / "build", cfg):
                    print(
                        f"    gcov {cov.file:20s} branches {cov.taken}/{cov.branches} taken ({cov.percent:.1f} %);"
                        f" never taken on lines {cov.never_taken_lines}"
                    )
    except KeyboardInterrupt:
        print("\ninterrupted: the lines above are what finished", file=sys.stderr)
        return cli.Exit.INTERRUPTED
    except (EvaError, OSError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.FAILED
    print(f"logs in {out}")
    done = [f"{len(jobs)} Eva analyses proven" if jobs else "no Eva analysis run"]
    done += ["libFuzzer clean"] if args.libfuzzer_runs else []
    print("RESULT: " + (", ".join(done) if ok else "FAILED (see above)"))
    return cli.Exit.OK if ok else cli.Exit.FAILED


if __name__ == "__main__":
    sys.exit(main())
