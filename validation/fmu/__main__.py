"""`python -m validation.fmu`: build (or take) the FMU and check it with fmpy, an independent FMI implementation.

    python -m validation.fmu [--fmu FILE] [--config FILE] [--variant paper|corrected]
                             [--precision double|float32] [--fmi 2|3] [--plot DIR]

Checks: (1) fmpy.validate_fmu reports nothing; (2) fmpy.simulate_fmu, fed the
C loop's plant states and references on the circle's first 20 s as an input
table, reproduces its tau; (3) the closed loop with the FMU as controller
(fmpy's FMU2Slave) and the C loop's own compiled plant equals the compiled C
loop bit for bit on the circle (double FMU; a float32 FMU is reported against
the double loop, not required equal); (4) the FMU state saved, restored and
serialized reproduces the following steps exactly; (5) where ecospy is
installed, the closed loop again with Ecos, a second independent importer,
as the master (skipped, not failed, without it); (6) where cmake is
installed, the binary rebuilt from sources/ by fmpy's CMake project (what
an importer does with a source FMU) passes (3) too. --plot DIR writes
DIR/fmu_circle.png (paths, inputs and the difference). Exit 1 if a check
fails, 2 on bad arguments, a bad configuration or fmpy missing.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from codegen.compiler import BuildError
from codegen.fmu import FMI_VERSIONS, PRECISIONS, FmuError, build_fmu, fmi_headers
from codegen.fmu_model import config_constants
from symbolic import cli
from symbolic.config import Config

from validation.sim.closed_loop import build_closed_loop
from validation.sim.references import get_reference
from validation.sim.simulate import Setup, run_c

from .checks import compare_closed_loop, rollback_reproduces, simulate_table, validate
from .ecos import ecos_unavailable
from .plots import plot_comparison
from .rebuild import RebuildError, cmake_unavailable, rebuild_from_sources

# fmpy's communication steps are (k+1)h - kh, off from h by up to ~4e-15 s within 20 s; with the input
# rates |T1|, |T2| below 1e4 N/s that moves tau by < 1e-10 N per step, < 1e-7 N over 2000 steps:
# 1e-6 N keeps a factor 10 (measured: ~2e-13 N).
TABLE_TOL = 1e-6
TABLE_SECONDS = 20.0
ROLLBACK_AT, ROLLBACK_STEPS = 1000, 50


def _config_of_fmu(fmu: Path) -> tuple[dict[str, object], str]:
    """The FMU's baked configuration constants (name -> value) and its precision, from its model description."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    consts = {v.name: v.start for v in md.modelVariables if v.name.startswith("config.")}
    precision = next(v.start for v in md.modelVariables if v.name == "precision")
    return consts, precision


def _check_fmu_matches(fmu: Path, cfg: Config) -> str | None:
    """Why ``fmu`` was not built from ``cfg`` (None if it was)."""
    consts, _ = _config_of_fmu(fmu)
    wanted = {name: value for name, value, _field in config_constants(cfg)}  # what the build of cfg lists
    extra = sorted(set(consts) - set(wanted))  # e.g. a tau_u_min, or [forward], the configuration leaves out
    if extra:
        return f"{extra[0]} = {consts[extra[0]]!r} in the FMU, left out in the configuration"
    for key, want in wanted.items():
        got = consts.get(key)
        same = got is not None and (
            (float(got) == want) if isinstance(want, float) else (str(got).lower() == str(want).lower())
        )
        if not same:
            return f"{key} = {got!r} in the FMU, {want!r} in the configuration"
    return None


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.fmu", __doc__.splitlines()[0])
    ap.add_argument("--fmu", type=Path, default=None, help="an FMU to check (default: build one with codegen.fmu)")
    cli.add_config_arguments(ap)
    ap.add_argument("--precision", choices=tuple(PRECISIONS), default=None, help="of the FMU built (default: double)")
    ap.add_argument("--fmi", choices=FMI_VERSIONS, default=None, help="FMI version of the FMU built (default: 2)")
    ap.add_argument("--plot", type=Path, default=None, metavar="DIR", help="write DIR/fmu_circle.png")
    args = ap.parse_args(argv)
    cfg = cli.configuration(args)
    try:
        fmi_headers(args.fmi or "2")  # fmpy: the headers for the build and the importer for the checks
    except FmuError as exc:
        raise cli.UsageError(str(exc)) from None
    if args.fmu is not None and not args.fmu.is_file():
        raise cli.UsageError(f"--fmu {args.fmu}: no such file")
    if args.fmu is not None and (args.precision is not None or args.fmi is not None):
        raise cli.UsageError("--precision and --fmi choose the FMU to build; with --fmu they come from the file")
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_fmu_check_") as tmp_name:
        tmp = Path(tmp_name)
        if args.fmu is None:
            try:
                fmu = build_fmu(cfg, tmp / "fmu", args.precision or "double", args.fmi or "2").path
            except (BuildError, FmuError) as exc:
                print(f"error: {exc}", file=sys.stderr)
                return cli.Exit.FAILED
            precision = args.precision or "double"
        else:
            fmu = args.fmu
            try:
                why = _check_fmu_matches(fmu, cfg)
                precision = str(_config_of_fmu(fmu)[1])
            except Exception as exc:  # fmpy's reader raises plain exceptions for a file that is no FMU
                raise cli.UsageError(f"--fmu {fmu}: not a readable FMU ({exc})") from None
            if why is not None:
                raise cli.UsageError(f"--fmu {fmu} was built from another configuration: {why}")
        return _run_checks(cfg, fmu, precision, tmp, args.plot)


def _tag(passed: bool, required: bool) -> str:
    """ok, FAIL, or info for a comparison a float32 FMU is not required to pass (the C loop is double)."""
    return "ok" if passed else ("FAIL" if required else "info")


def _run_checks(cfg: Config, fmu: Path, precision: str, tmp: Path, plot_dir: Path | None) -> int:
    ok = True
    from fmpy import read_model_description

    print(f"FMU {fmu} (FMI {read_model_description(str(fmu)).fmiVersion}, {precision})")
    problems = validate(fmu)
    print(f"[{'ok' if not problems else 'FAIL'}] fmpy.validate_fmu: {len(problems)} problem(s)")
    for p in problems:
        print(f"       {p}")
    ok &= not problems

    setup = Setup.paper(get_reference("circle"), cfg)
    try:
        loop = build_closed_loop(cfg, setup.plant, setup.substeps, tmp / "loop")
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.FAILED
    exact = precision == "double"  # the C loop runs the double controller

    short = run_c(setup.with_(duration=TABLE_SECONDS), loop)
    res = simulate_table(fmu, short)
    d = max(
        float(np.max(np.abs(res["tau_u"][1:] - short.tau[:, 0]))),
        float(np.max(np.abs(res["tau_r"][1:] - short.tau[:, 1]))),
    )
    good = bool(d <= TABLE_TOL) or not exact
    print(
        f"[{_tag(d <= TABLE_TOL, exact)}] fmpy.simulate_fmu, input table of the C loop's first {TABLE_SECONDS:g} s "
        f"({short.completed} steps): max |tau - tau_C| = {d:.3g} (tolerance "
        f"{TABLE_TOL:g}{'' if exact else ', not applied to float32'})"
    )
    ok &= good

    cmp = compare_closed_loop(setup, fmu, loop, cfg=cfg)
    n_entries = sum(getattr(cmp.c, a).size for a in ("X", "ctrl", "tau"))
    good = cmp.identical or not exact
    print(
        f"[{_tag(cmp.identical, exact)}] closed loop, circle, {cmp.fmu.completed} of {cmp.c.completed} steps: "
        f"FMU vs C loop {'bit-identical' if cmp.identical else 'differs'} "
        f"({sum(cmp.differing.values())} of {n_entries} entries differ; "
        f"max |dX| = {cmp.max_abs_diff['X']:.3g}, |dctrl| = {cmp.max_abs_diff['ctrl']:.3g}, "
        f"|dtau| = {cmp.max_abs_diff['tau']:.3g}); "
        f"FMU loop {cmp.fmu.wall_time:.1f} s wall"
    )
    ok &= good

    why = ecos_unavailable()
    if why is not None:
        print(f"[skip] closed loop through Ecos, a second importer: {why}")
    else:
        from importlib.metadata import version

        e = compare_closed_loop(setup, fmu, loop, "ecos", cfg)
        good = e.identical or not exact
        print(
            f"[{_tag(e.identical, exact)}] closed loop through Ecos (ecospy {version('ecospy')}), circle, "
            f"{e.fmu.completed} steps: "
            f"{'bit-identical' if e.identical else 'differs'} ({sum(e.differing.values())} entries differ, "
            f"max |dX| = {e.max_abs_diff['X']:.3g})"
        )
        ok &= good

    why = cmake_unavailable()
    if why is not None:
        print(f"[skip] binary rebuilt from sources/ by fmpy's CMake project: {why}")
    else:
        try:
            rebuilt, warnings = rebuild_from_sources(fmu, tmp / "rebuilt")
        except RebuildError as exc:
            print(f"[FAIL] binary rebuilt from sources/ by fmpy's CMake project: {exc}")
            ok = False
        else:
            r = compare_closed_loop(setup, rebuilt, loop, cfg=cfg)
            good = not warnings and (r.identical or not exact)
            print(
                f"[{_tag(not warnings and r.identical, exact)}] binary rebuilt from sources/ by fmpy's CMake project "
                f"(all warnings on: {'none' if not warnings else warnings}): closed loop {r.fmu.completed} steps "
                f"{'bit-identical' if r.identical else 'differs'}"
            )
            ok &= good

    same = rollback_reproduces(fmu, cmp.c, ROLLBACK_AT, ROLLBACK_STEPS, cfg)
    print(
        f"[{'ok' if same else 'FAIL'}] FMU state saved at step {ROLLBACK_AT}, restored (set and deserialized): "
        f"the next {ROLLBACK_STEPS} steps {'repeat exactly' if same else 'differ'}"
    )
    ok &= same
    if plot_dir is not None:
        print(f"wrote {plot_comparison(cmp, plot_dir / 'fmu_circle.png')}")
    return cli.Exit.OK if ok else cli.Exit.FAILED


if __name__ == "__main__":
    sys.exit(main())
