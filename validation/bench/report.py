"""The table: Row, every row key in order, the targets, the machine line, bench.md and bench.json."""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import subprocess
from dataclasses import asdict, dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from symbolic import cli
from validation.host.build import find_compiler
from .toolchain import BENCH_FLAGS


@dataclass
class Row:
    """One line of the table: what was measured, against what, its value and its ratio to our C double step."""

    key: str
    group: str
    what: str
    value: float | None
    unit: str
    lo: float | None = None  # min over repeats (timings)
    hi: float | None = None  # max over repeats
    ratio: float | None = None  # value / (the same metric for our C double step)
    note: str = ""


#: Every row the table has, in order (the test checks these).
ROW_KEYS = (
    "c_double",
    "c_float32",
    "c_double_noguards",
    "sympy_peer",
    "symforce_peer",
    "chain_c_double",
    "chain_c_float32",
    "chain_c_double_noguards",
    "chain_sympy_peer",
    "chain_symforce_peer",
    "rec_c_double",
    "rec_c_float32",
    "rec_c_double_noguards",
    "rec_sympy_peer",
    "rec_symforce_peer",
    "diag_casadi_raw",
    "diag_recip",
    "diag_finite",
    "diag_nonull",
    "diag_ng_cut",
    "diag_ng_notrig",
    "numpy_call",
    "numpy_vector",
    "casadi_call",
    "casadi_buffer",
    "casadi_map",
    "ops_casadi",
    "ops_casadi_noguards",
    "ops_sympy_peer",
    "ops_symforce_peer",
    "ir_c_double",
    "ir_c_float32",
    "ir_c_double_noguards",
    "ir_sympy_peer",
    "ir_symforce_peer",
    "ir_m4f",
    "ir_m4f_double",
    "cycles_m4f_ctl_step",
    "cycles_m4f_ctl_step_longest",
    "size_c_double",
    "size_c_double_noguards",
    "size_sympy_peer",
    "size_symforce_peer",
    "pow_symforce_peer",
    "size_m4f_float32",
    "loop_single",
    "loop_batch",
    "campaign_loop_only",
    "campaign_inprocess",
    "campaign_dask_1",
    "campaign_dask_2",
    "time_prove",
    "time_export",
)


def median_min_max(xs: list[float]) -> tuple[float, float, float]:
    return statistics.median(xs), min(xs), max(xs)


def optional_ratio(v: float | None, ref: float | None) -> float | None:
    """v / ref, or None where either is missing (a tool not available) or zero."""
    return (v / ref) if (v and ref) else None


def timing_row(
    key: str, group: str, what: str, xs: list[float], ref_ns: float, unit: str = "ns/call", note: str = ""
) -> Row:
    """A timed row: median (min - max) over repeats, ratio to our C double step's ``ref_ns``."""
    med, lo, hi = median_min_max(xs)
    return Row(key, group, what, med, unit, lo, hi, med / ref_ns, note)


def _at_least(v: float | None, ref_ns: float, goal: float) -> tuple:
    """(v / ref_ns, '>= goal', met) for a speed-up target; value and met None where v was not measured."""
    if v is None:
        return (None, f">= {goal:g}", None)
    return (v / ref_ns, f">= {goal:g}", v / ref_ns >= goal)


def _ratio_target(what: str, per: dict[str, list[float]], peer: str, goal: float) -> tuple:
    """(target, our guards-off C / peer, '<= goal', met) from per-round ns; met None when the peer is absent."""
    if not per.get(peer):
        return (what, None, f"<= {goal:g}", None)
    r = statistics.median(per["c_double_noguards"]) / statistics.median(per[peer])
    return (what, r, f"<= {goal:g}", r <= goal)


def targets(
    rows: list[Row],
    c_ns: dict[str, list[float]],
    c_chain: dict[str, list[float]],
    tool_times: dict[str, tuple[float | None, str]],
) -> list[dict]:
    """The goals the table is read against, each with its value and whether it is met (None: not measured)."""
    val = {r.key: r.value for r in rows}
    ref_ns = statistics.median(c_ns["c_double"])
    peer_ns = statistics.median(c_ns["sympy_peer"])
    (t_prove, n_prove), (t_exp, n_exp) = tool_times["time_prove"], tool_times["time_export"]
    cyc, cyc_max = val["cycles_m4f_ctl_step"], val["cycles_m4f_ctl_step_longest"]
    goals = [
        _ratio_target("C double step <= 0.8x the SymPy peer (guards off, like for like)", c_ns, "sympy_peer", 0.8),
        ("C double step (default) <= 0.8x the SymPy peer", ref_ns / peer_ns, "<= 0.8", ref_ns / peer_ns <= 0.8),
        _ratio_target(
            "C double step <= 0.6x SymForce (guards off, like for like), tight loop", c_ns, "symforce_peer", 0.6
        ),
        _ratio_target(
            "C double step <= 0.6x SymForce (guards off, like for like), chained", c_chain, "symforce_peer", 0.6
        ),
        (
            "float32 ctl_step on the M4F <= 1,000 estimated cycles mean (<= 6 us at 168 MHz); stated worst case: "
            + (f"longest call {cyc_max:.0f} cycles = {cyc_max / 168:.2f} us" if cyc_max else "n/a"),
            cyc,
            "<= 1000",
            (cyc <= 1000) if cyc is not None else None,
        ),
        ("C double step >= 300x faster than numpy per call", *_at_least(val["numpy_call"], ref_ns, 300)),
        (
            "closed loop >= 1000x real time (600 s circle, dt 0.01)",
            val["loop_single"],
            ">= 1000",
            val["loop_single"] >= 1000,
        ),
        (
            "python -m symbolic.prove < 30 s",
            t_prove,
            "< 30 s",
            (t_prove < 30) if t_prove is not None and not n_prove else None,
        ),
        ("python -m codegen.export < 10 s", t_exp, "< 10 s", (t_exp < 10) if t_exp is not None and not n_exp else None),
    ]
    return [{"target": t, "value": v, "goal": g, "met": ok} for t, v, g, ok in goals]


def machine() -> dict[str, str]:
    cpu = ""
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = find_compiler()
    ccv = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()
    return {
        "cpu": cpu or platform.processor(),
        "nproc": str(os.cpu_count()),
        "system": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "casadi": ca.__version__,
        "cc": ccv[0] if ccv else cc,
        "flags": " ".join(BENCH_FLAGS),
    }


def _fmt(x: float | None) -> str:
    if x is None:
        return "n/a"
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1e5 or a < 1e-2:
        return f"{x:.3g}"
    if a >= 100:
        return f"{x:.0f}"
    if a >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}"


def markdown(result: dict, command: str) -> str:
    mc = result["machine"]
    out = [
        f"`{command}` on {mc['cpu']}, {mc['nproc']} cores ({mc['system']}; {mc['cc']}, `{mc['flags']}`; "
        f"Python {mc['python']}, numpy {mc['numpy']}, CasADi {mc['casadi']}).",
        "",
        "| group | what | value | min - max | unit | vs our C double step | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        spread = f"{_fmt(r.lo)} - {_fmt(r.hi)}" if r.lo is not None else ""
        ratio = f"{_fmt(r.ratio)}x" if r.ratio is not None else ""
        out.append(f"| {r.group} | {r.what} | {_fmt(r.value)} | {spread} | {r.unit} | {ratio} | {r.note} |")
    out += ["", "| target | value | goal | met |", "|---|---|---|---|"]
    for t in result["targets"]:
        met = {True: "yes", False: "**no**", None: "n/a"}[t["met"]]
        out.append(f"| {t['target']} | {_fmt(t['value'])} | {t['goal']} | {met} |")
    return "\n".join(out) + "\n"


def _jsonable(result: dict, command: str) -> dict:
    d = dict(result)
    d["rows"] = [asdict(r) for r in result["rows"]]
    d["command"] = command
    return d


def write_report(out: Path, md: str, result: dict, command: str) -> None:
    """bench.md (the table as printed), bench.json (every row, the machine, sizes, targets, details) into ``out``.

    With the M4F cycle rows measured, also m4f_cycles.png (cycles per call, by instruction class), linked from bench.md.
    """
    out.mkdir(parents=True, exist_ok=True)
    cyc = result.get("details", {}).get("m4f_cycle_model") or {}
    if cyc.get("per_call"):
        from validation.target.trace import plot_cycles

        plot_cycles(out / "m4f_cycles.png", cyc["per_call"], cyc["by_kind"], cyc["by_kind"].get("branch refills", 0.0))
        md += "\n![estimated cycles per call of the float32 ctl_step on the Cortex-M4F](m4f_cycles.png)\n"
    # the pair whole or not at all, even under Ctrl-C
    cli.write_files(
        out, {"bench.md": md, "bench.json": json.dumps(_jsonable(result, command), indent=2, default=str) + "\n"}
    )
