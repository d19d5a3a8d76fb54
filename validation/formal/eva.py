"""Frama-C/Eva on one precision's C API: the generated driver (generated/analysis/PREFIX_eva.c), one analysis,
its summary.

Two analyses per precision (the driver's EVA_INPUTS):

- ``any``: every bit pattern of every input (NaN, +-Inf, beyond the domain),
  each pointer valid or NULL, any state in the box; ``-warn-special-float
  none`` (NaN inputs are legal), so the alarms are undefined behaviour,
  invalid memory accesses, uninitialised reads, division by zero, and the
  ACSL assertions of the driver (outputs finite and within the limits,
  status bits, the state in the box after an accepted step).
- ``domain``: inputs inside the header's domain, state in the box;
  ``-warn-special-float non-finite``: an alarm for any operation of the
  step that could yield NaN or an infinity, and ERR_NUMERIC asserted
  unreachable.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from codegen.precision import by_prefix
from symbolic.config import Config

__all__ = [
    "ANALYSES",
    "EVA_OPTIONS",
    "COVERAGE_OPTIONS",
    "EXPECTED",
    "EXPECTED_BY_SHAPE",
    "DEFAULT_SHAPE",
    "Expected",
    "EvaError",
    "EvaResult",
    "code_shape",
    "frama_c_version",
    "run_eva",
]

#: analysis -> (driver macros, -warn-special-float)
ANALYSES = {"any": ("-DEVA_INPUTS=1 -DEVA_STATE=1", "none"), "domain": ("-DEVA_INPUTS=2 -DEVA_STATE=1", "non-finite")}

#: Options common to every analysis. Precision 11 (slevel and trace
#: partitioning) is what separates the branches of the generated
#: conditionals; below it Eva merges them and loses the guards' bounds.
EVA_OPTIONS = ("-machdep", "x86_64", "-eva", "-eva-precision", "11", "-eva-no-show-progress")


#: After the analysis, in the same run: the Metrics plugin's statements reached by Eva, per function
#: ("NAME: R stmts out of T (P%)"); the Eva summary gives only the total over all functions.
COVERAGE_OPTIONS = ("-then", "-metrics-eva-cover")


@dataclass(frozen=True)
class Expected:
    """What one analysis must show to count as a proof: its properties, all valid, and its coverage.

    Eva neither proves nor counts a property in code it finds unreachable, so "no alarm, nothing
    unknown" also holds for a step whose accepted branch became dead. The counts and floors below
    are those of a run of the generated C (docs/formal.md); a change that makes any of the law dead,
    or adds properties, shows as a shortfall here, to be understood before the table is updated.
    """

    valid: tuple[tuple[str, int], ...]  # (property category of Eva's summary, how many must be valid)
    coverage: tuple[tuple[str, float], ...]  # (function, least % of its statements Eva must reach)


#: (prefix, analysis) -> Expected, from the run of docs/formal.md ("The verdict"). Floors: the measured
#: percentages truncated to 0.1 %, so that one statement more that Eva cannot reach, in ctl_step (182
#: statements) or in the law (516-517), falls below them. In 'domain' every input is inside the domain:
#: ctl_step's refusals (ERR_INPUT, ERR_NUMERIC) are dead by design, hence its lower floor there.
EXPECTED: dict[tuple[str, str], Expected] = {
    ("uuv_dsmc", "any"): Expected(
        (("Assertions", 8), ("Preconditions", 3)), (("uuv_dsmc_ctl_step", 91.7), ("step_status_body", 94.1))
    ),  # 167/182, 486/516
    ("uuv_dsmc", "domain"): Expected(
        (("Assertions", 9), ("Preconditions", 8)), (("uuv_dsmc_ctl_step", 74.1), ("step_status_body", 94.1))
    ),  # 135/182, 486/516
    ("uuv_dsmc_f32", "any"): Expected(
        (("Assertions", 8), ("Preconditions", 5)), (("uuv_dsmc_f32_ctl_step", 91.7), ("step_status_body", 94.1))
    ),  # 167/182, 487/517
    ("uuv_dsmc_f32", "domain"): Expected(
        (("Assertions", 9), ("Preconditions", 8)), (("uuv_dsmc_f32_ctl_step", 74.1), ("step_status_body", 94.1))
    ),  # 135/182, 487/517
}


#: The options that change which code the export emits (not only its constants), as code_shape names them.
_SHAPE_OPTIONS = ("variant", "switching", "guards", "projection", "forward", "delay_steps")
DEFAULT_SHAPE = "default"


def code_shape(cfg: Config | None = None) -> str:
    """The shape of the C ``cfg`` exports: 'default', or the structural options it changes ('forward',
    'delay_steps=2', ...; [forward] warm_start and an asymmetric tau_u_min too). Numbers (gains, vehicle,
    limits) change constants only, so every configuration of one shape has the same statements and the
    same properties for Eva."""
    cfg = cfg or Config()
    base = Config()
    changed = [
        f"{n}={getattr(cfg.options, n)}" for n in _SHAPE_OPTIONS if getattr(cfg.options, n) != getattr(base.options, n)
    ]
    if cfg.options.forward and cfg.forward.warm_start:
        changed.append("warm_start=True")
    if not cfg.options.tau_u_symmetric:
        changed.append("tau_u_min")
    return ", ".join(c.replace("forward=True", "forward") for c in changed) or DEFAULT_SHAPE


#: code shape -> (prefix, analysis) -> Expected: the default configuration's table and those measured for the
#: options of issues 22 and 23 (docs/formal.md, "Other configurations"). A shape with no table is NOT PROVEN
#: until its run has been read and its line added here.
EXPECTED_BY_SHAPE: dict[str, dict[tuple[str, str], Expected]] = {
    DEFAULT_SHAPE: EXPECTED,
    "forward": {
        ("uuv_dsmc_f32", "any"): Expected(
            (("Assertions", 9), ("Preconditions", 8)), (("uuv_dsmc_f32_ctl_step", 89.2), ("step_status_body", 92.7))
        ),  # 175/196, 821/885
        ("uuv_dsmc_f32", "domain"): Expected(
            (("Assertions", 10), ("Preconditions", 19)), (("uuv_dsmc_f32_ctl_step", 72.9), ("step_status_body", 92.7))
        ),  # 143/196, 821/885
        ("uuv_dsmc", "any"): Expected(
            (("Assertions", 9), ("Preconditions", 6)), (("uuv_dsmc_ctl_step", 89.2), ("step_status_body", 93.0))
        ),  # 175/196, 823/884
        ("uuv_dsmc", "domain"): Expected(
            (("Assertions", 10), ("Preconditions", 19)), (("uuv_dsmc_ctl_step", 72.9), ("step_status_body", 93.0))
        ),  # 143/196, 823/884
    },
    "delay_steps=2": {
        ("uuv_dsmc_f32", "any"): Expected(
            (("Assertions", 10), ("Preconditions", 5)), (("uuv_dsmc_f32_ctl_step", 86.8), ("step_status_body", 97.0))
        ),  # 179/206, 972/1002
        ("uuv_dsmc_f32", "domain"): Expected(
            (("Assertions", 11), ("Preconditions", 10)), (("uuv_dsmc_f32_ctl_step", 71.3), ("step_status_body", 97.0))
        ),  # 147/206, 972/1002
        ("uuv_dsmc", "any"): Expected(
            (("Assertions", 10), ("Preconditions", 3)), (("uuv_dsmc_ctl_step", 86.8), ("step_status_body", 97.0))
        ),  # 179/206, 971/1001
        ("uuv_dsmc", "domain"): Expected(
            (("Assertions", 11), ("Preconditions", 8)), (("uuv_dsmc_ctl_step", 71.3), ("step_status_body", 97.0))
        ),  # 147/206, 971/1001
    },
    "forward, delay_steps=2": {
        ("uuv_dsmc_f32", "any"): Expected(
            (("Assertions", 10), ("Preconditions", 8)), (("uuv_dsmc_f32_ctl_step", 85.0), ("step_status_body", 95.5))
        ),  # 187/220, 1305/1366
        ("uuv_dsmc_f32", "domain"): Expected(
            (("Assertions", 11), ("Preconditions", 21)), (("uuv_dsmc_f32_ctl_step", 70.4), ("step_status_body", 95.5))
        ),  # 155/220, 1305/1366
        ("uuv_dsmc", "any"): Expected(
            (("Assertions", 10), ("Preconditions", 6)), (("uuv_dsmc_ctl_step", 85.0), ("step_status_body", 95.5))
        ),  # 187/220, 1304/1365
        ("uuv_dsmc", "domain"): Expected(
            (("Assertions", 11), ("Preconditions", 19)), (("uuv_dsmc_ctl_step", 70.4), ("step_status_body", 95.5))
        ),  # 155/220, 1304/1365
    },
    # measured on the +239 / -133 N export of docs/formal.md: the default table's counts and floors
    "tau_u_min": {k: EXPECTED[k] for k in (("uuv_dsmc_f32", "domain"), ("uuv_dsmc", "any"))},
}


class EvaError(RuntimeError):
    """Frama-C is missing, failed, or printed no summary."""


@dataclass(frozen=True)
class EvaResult:
    prefix: str
    analysis: str
    alarms: int
    assertions: tuple[int, int, int]  # valid, unknown, invalid
    seconds: float
    command: list[str]
    log: str
    properties: dict[str, tuple[int, int, int]] = field(default_factory=dict)  # category -> valid, unknown, invalid
    coverage: dict[str, tuple[int, int]] = field(default_factory=dict)  # function -> statements reached, total
    shape: str = DEFAULT_SHAPE  # code_shape of the configuration the C was exported from

    @property
    def expected(self) -> Expected | None:
        """This analysis' line of EXPECTED_BY_SHAPE (None: no expectations for its shape)."""
        return EXPECTED_BY_SHAPE.get(self.shape, {}).get((self.prefix, self.analysis))

    def percent(self, function: str) -> float:
        """% of ``function``'s statements Eva reached (0 for a function it never analysed)."""
        reached, total = self.coverage.get(function, (0, 0))
        return 100.0 * reached / total if total else 0.0

    def shortfalls(self, expected: Expected | None = None) -> list[str]:
        """What falls short of the analysis' expectations (EXPECTED), one phrase each; empty if proven."""
        exp = expected if expected is not None else self.expected
        out = [f"{self.alarms} alarm(s)"] if self.alarms else []
        if exp is None:
            return out + [
                f"no expectations for {self.prefix} {self.analysis} of C shaped '{self.shape}' in "
                "validation/formal/eva.py EXPECTED_BY_SHAPE (measure it, read the run, add its line)"
            ]
        for category, (_valid, unknown, invalid) in self.properties.items():
            if unknown or invalid:
                out.append(f"{category.lower()}: {unknown} unknown, {invalid} invalid")
        for category, want in exp.valid:
            got = self.properties.get(category, (0, 0, 0))[0]
            if got != want:
                out.append(f"{category.lower()}: {got} valid, expected {want}")
        for function, floor in exp.coverage:
            reached, total = self.coverage.get(function, (0, 0))
            if self.percent(function) < floor:
                out.append(
                    f"{function}: {reached} of {total} statements reached ({self.percent(function):.1f} %), "
                    f"floor {floor:.1f} %"
                )
        return out

    @property
    def proven(self) -> bool:
        return not self.shortfalls()

    def alarm_lines(self) -> list[str]:
        """The alarm messages, one line each (file:line: what)."""
        out = []
        lines = self.log.splitlines()
        for i, ln in enumerate(lines):
            if ln.startswith("[eva:alarm]"):
                nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
                out.append(f"{ln[len('[eva:alarm] ') :].replace(' Warning: ', ' ').strip()} {nxt}".strip())
        return out


def frama_c_version() -> str:
    exe = shutil.which("frama-c")
    if exe is None:
        raise EvaError("frama-c not found (Debian: apt-get install frama-c-base)")
    return subprocess.run([exe, "-version"], capture_output=True, text=True).stdout.strip()


def run_eva(
    prefix: str,
    analysis: str,
    source_dir: Path,
    driver: Path | None = None,
    extra: tuple[str, ...] = (),
    timeout: float = 1800.0,
    shape: str = DEFAULT_SHAPE,
) -> EvaResult:
    """Analyse PREFIX_api.c + PREFIX.c + the driver (default: source_dir/analysis/PREFIX_eva.c), the C of a
    configuration of code shape ``shape`` (:func:`code_shape`), whose expectations the verdict reads."""
    if analysis not in ANALYSES:
        raise ValueError(f"analysis {analysis!r}: one of {', '.join(ANALYSES)}")
    exe = shutil.which("frama-c")
    if exe is None:
        raise EvaError("frama-c not found (Debian: apt-get install frama-c-base)")
    source_dir = Path(source_dir)
    p = by_prefix(prefix)
    driver = Path(driver) if driver is not None else source_dir / p.eva_driver
    macros, special = ANALYSES[analysis]
    cmd = [
        exe,
        *EVA_OPTIONS,
        "-warn-special-float",
        special,
        *extra,
        f"-cpp-extra-args={macros} -I{source_dir}",
        str(source_dir / p.api_source),
        str(source_dir / p.source),
        str(driver),
        *COVERAGE_OPTIONS,
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    seconds = time.perf_counter() - t0
    log = proc.stdout + proc.stderr
    m = re.search(r"(\d+) alarms? generated by the analysis", log)
    props = {c: (int(v), int(u), int(i)) for c, v, u, i in _PROPERTY_LINE.findall(log)}
    cover = {f: (int(r), int(t)) for f, r, t in _COVERAGE_LINE.findall(log.partition("Statements analyzed by Eva")[2])}
    if (
        proc.returncode != 0
        or m is None
        or "Assertions" not in props
        or not cover
        or "done for function main" not in log
    ):
        raise EvaError(f"frama-c failed on {prefix} ({analysis}), exit {proc.returncode}:\n{log[-3000:]}")
    return EvaResult(prefix, analysis, int(m.group(1)), props["Assertions"], seconds, cmd, log, props, cover, shape)


#: "    Assertions        8 valid     0 unknown     0 invalid      8 total" (Eva's summary, one per category)
_PROPERTY_LINE = re.compile(r"^\s+([A-Z][\w ]*?)\s+(\d+) valid\s+(\d+) unknown\s+(\d+) invalid\s+\d+ total", re.M)
#: "  uuv_dsmc_f32_ctl_step: 175 stmts out of 182 (96.2%)" (the Metrics plugin's -metrics-eva-cover)
_COVERAGE_LINE = re.compile(r"^\s+(\w+): (\d+) stmts out of (\d+) \(", re.M)
