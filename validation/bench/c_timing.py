"""The C step timed by the driver: tight loop, chained calls, recorded closed loop, and the diagnostics."""

from __future__ import annotations

import statistics
from pathlib import Path

from .impls import PEER_KEYS, Impl
from .report import Row, timing_row
from .sizes import Sizes
from .toolchain import run_checked

#: Notes of the tight-loop rows (the peer's is its ratio to our guards-off C, see tight_loop_rows).
TIGHT_LOOP_NOTES = {
    "c_double": "reference row: the default law (guards on), as committed",
    "c_float32": "float32 on the host (sinf, cosf, sqrtf)",
    "c_double_noguards": "like for like with the peer: same law, same inputs/outputs",
    "sympy_peer": "",
    "symforce_peer": "",
}


def time_c(runs: list[tuple[str, str, Path, list[Impl]]], sz: Sizes) -> dict[str, dict[str, list[float]]]:
    """ns per call per round, {run name: {impl key: [...]}} for runs (name, driver mode, input file, impls).

    Rounds are interleaved over every run and implementation, so machine drift hits all alike.
    """
    per: dict[str, dict[str, list[float]]] = {name: {im.key: [] for im in ims} for name, _, _, ims in runs}
    for _ in range(sz.rounds):
        for name, mode, inputs, ims in runs:
            for im in (im for im in ims if im.available):
                out = run_checked([str(im.exe), mode, str(inputs), str(sz.n_rows), str(sz.calls), "2"]).stdout
                ns = [float(ln.split()[1]) for ln in out.splitlines() if ln.startswith("ns_per_call")]
                per[name][im.key].append(ns[-1])  # the first repeat is the warm-up
    return per


def _noguards_vs(per: dict[str, list[float]], peer: str) -> str:
    ours_ng, other = statistics.median(per["c_double_noguards"]), statistics.median(per[peer])
    return f"ours guards off / this peer = {ours_ng / other:.2f}"


def _na_row(key: str, group: str, im: Impl) -> Row:
    return Row(key, group, im.label, None, "ns/call", note=f"n/a ({im.unavailable})")


def _with_peer_notes(
    rows: list[Row], impls: list[Impl], per: dict[str, list[float]], extra: dict[str, str] | None = None
) -> list[Row]:
    """Append to each peer's row its ratio to our guards-off C (and ``extra[key]``)."""
    for r, im in zip(rows, impls):
        if im.key in PEER_KEYS and im.available:
            r.note = "; ".join(x for x in (r.note, _noguards_vs(per, im.key), (extra or {}).get(im.key, "")) if x)
    return rows


def tight_loop_rows(
    impls: list[Impl], c_ns: dict[str, list[float]], agreement: dict[str, float], ref_ns: float
) -> list[Row]:
    """'C step, tight loop (independent calls)': the compared implementations, the peers last."""
    group = "C step, tight loop (independent calls)"
    rows = [
        timing_row(im.key, group, im.label, c_ns[im.key], ref_ns, note=TIGHT_LOOP_NOTES[im.key])
        if im.available
        else _na_row(im.key, group, im)
        for im in impls
    ]
    agrees = {k: f"agrees to {agreement[k]:.1e} (rel.)" for k in PEER_KEYS if k in agreement}
    return _with_peer_notes(rows, impls, c_ns, agrees)


def chained_rows(impls: list[Impl], c_chain: dict[str, list[float]], ref_ns: float) -> list[Row]:
    """'C step, chained calls (latency)': ratios to the tight loop, and to our chained C double in the note."""
    group = "C step, chained calls (latency)"
    ref_chain = statistics.median(c_chain["c_double"])
    rows = [
        timing_row(
            f"chain_{im.key}",
            group,
            im.label,
            c_chain[im.key],
            ref_ns,
            note="each call waits for the previous result"
            + (
                f"; ratio vs our chained C double: {statistics.median(c_chain[im.key]) / ref_chain:.2f}"
                if im.key != "c_double"
                else ""
            ),
        )
        if im.available
        else _na_row(f"chain_{im.key}", group, im)
        for im in impls
    ]
    return _with_peer_notes(rows, impls, c_chain)


def recorded_rows(impls: list[Impl], c_rec: dict[str, list[float]], n_rows: int, ref_ns: float) -> list[Row]:
    """'C step, recorded closed loop (chained)': the circle run's first ``n_rows`` inputs, in order."""
    group = "C step, recorded closed loop (chained)"
    ref_rec = statistics.median(c_rec["c_double"])
    rows = [
        timing_row(
            f"rec_{im.key}",
            group,
            im.label,
            c_rec[im.key],
            ref_ns,
            note=f"first {n_rows} periods of the circle run, in order, chained"
            + (
                f"; ratio vs our C double here: {statistics.median(c_rec[im.key]) / ref_rec:.2f}"
                if im.key != "c_double"
                else ""
            ),
        )
        if im.available
        else _na_row(f"rec_{im.key}", group, im)
        for im in impls
    ]
    return _with_peer_notes(rows, impls, c_rec)


def diagnostic_rows(
    impls: list[Impl], c_ns: dict[str, list[float]], c_chain: dict[str, list[float]], ref_ns: float
) -> list[Row]:
    """'diagnostics (what limits the step)': variants of our C double, tight loop, with their chained time.

    The ``diag_ng_*`` variants are of the guards-off C and compare with its chained time (the SymForce
    row's reference); they compute other numbers on purpose, which the note says.
    """
    refs = {
        True: (statistics.median(c_chain["c_double_noguards"]), "our chained C double, guards off"),
        False: (statistics.median(c_chain["c_double"]), "our chained C double"),
    }
    rows = []
    for im in impls:
        ch = statistics.median(c_chain[im.key])
        ref_chain, ref_what = refs[im.key.startswith("diag_ng_")]
        note = f"chained {ch:.1f} ns ({ch / ref_chain:.2f}x {ref_what})"
        if im.timing_only:
            note += f"; timing only, its numbers differ on purpose ({im.timing_only})"
        rows.append(timing_row(im.key, "diagnostics (what limits the step)", im.label, c_ns[im.key], ref_ns, note=note))
    return rows
