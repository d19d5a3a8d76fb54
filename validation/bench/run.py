"""run_bench: build and check the implementations, then measure every group of rows in table order."""

from __future__ import annotations

import statistics
from dataclasses import asdict
from pathlib import Path
from typing import Callable

from .campaign_rows import campaign_rows
from .c_timing import chained_rows, diagnostic_rows, recorded_rows, tight_loop_rows, time_c
from .code_size import code_size_rows
from .impls import MAIN_KEYS, check_agreement, prepare_impls, write_random_inputs
from .instructions import callgrind, host_instruction_rows, m4f_cycle_rows, m4f_instruction_rows, m4f_instructions
from .loop_rows import build_loop, closed_loop_rows, time_closed_loop, write_recorded_inputs
from .op_counts import casadi_op_histogram, op_count_rows
from .python_rows import python_rows, time_python
from .report import ROW_KEYS, Row, machine, targets
from .sizes import Sizes
from .tooling import time_tooling, tooling_rows


def run_bench(sz: Sizes, build: Path, log: Callable[[str], None] = print) -> dict:
    """Measure everything; returns {'rows': [Row...], 'machine': ..., 'targets': [...], 'details': ...}."""
    build.mkdir(parents=True, exist_ok=True)
    log("building the C implementations ...")
    impls, extra = prepare_impls(build)
    by = {im.key: im for im in impls}
    inputs = build / "inputs.bin"
    inp = write_random_inputs(inputs, sz.n_rows)
    agreement = check_agreement(impls, inputs, sz.n_rows, build, inp)
    log("agreement with our C double (max rel. diff): " + ", ".join(f"{k} {v:.2g}" for k, v in agreement.items()))
    main_impls = [im for im in impls if im.key in MAIN_KEYS]
    diag_impls = [im for im in impls if im.key not in MAIN_KEYS]
    loop = build_loop(build)
    recorded = build / "recorded.bin"
    rec = write_recorded_inputs(recorded, sz.n_rows, loop)
    rec_agreement = check_agreement(main_impls, recorded, sz.n_rows, build, rec, "_rec")
    log("on the recorded closed-loop inputs: " + ", ".join(f"{k} {v:.2g}" for k, v in rec_agreement.items()))

    log(f"timing the C step: {sz.rounds} rounds x {sz.calls} calls per implementation and mode ...")
    c_all = time_c(
        [("time", "time", inputs, impls), ("chain", "chain", inputs, impls), ("rec", "chain", recorded, main_impls)], sz
    )
    c_ns, c_chain, c_rec = c_all["time"], c_all["chain"], c_all["rec"]
    ref_ns = statistics.median(c_ns["c_double"])
    rows: list[Row] = [
        *tight_loop_rows(main_impls, c_ns, agreement, ref_ns),
        *chained_rows(main_impls, c_chain, ref_ns),
        *recorded_rows(main_impls, c_rec, sz.n_rows, ref_ns),
        *diagnostic_rows(diag_impls, c_ns, c_chain, ref_ns),
    ]

    log("timing the Python rows ...")
    rows += python_rows(time_python(inp, extra["functions"]["default"], sz), sz, ref_ns)

    hists = {k: casadi_op_histogram(f) for k, f in extra["functions"].items()}
    rows += op_count_rows(extra["functions"], hists, extra["peer"], extra["symforce"], by["symforce_peer"].unavailable)

    log("callgrind ...")
    grind, shares = {}, {}
    for im in main_impls:
        grind[im.key], shares[im.key] = callgrind(im, inputs, sz, build)
    rows += host_instruction_rows(main_impls, grind, shares)
    log("PIL (validation.pil) ...")
    rows += m4f_instruction_rows(m4f_instructions(build), grind["c_double"])
    log("cycle estimate on the Cortex-M4F (QEMU instruction trace) ...")
    cyc_rows, cycles = m4f_cycle_rows(build, sz)
    rows += cyc_rows

    rows += code_size_rows(by, build)

    log("closed loop ...")
    rows += closed_loop_rows(time_closed_loop(sz, loop), sz, ref_ns)
    log(f"campaign runs: C loop alone, in-process, Dask with 1 and 2 workers ({sz.campaign_runs} runs each) ...")
    rows += campaign_rows(sz)

    log("timing prove and export ...")
    tool_times = time_tooling(sz)
    rows += tooling_rows(tool_times, ref_ns)

    assert tuple(r.key for r in rows) == ROW_KEYS, [r.key for r in rows]
    return {
        "rows": rows,
        "machine": machine(),
        "sizes": asdict(sz),
        "targets": targets(rows, c_ns, c_chain, tool_times),
        "details": {
            "agreement_max_rel_diff": agreement,
            "c_ns_per_round": c_ns,
            "casadi_op_histogram": hists,
            "sympy_peer_op_histogram": extra["peer"].op_histogram,
            "m4f_cycle_model": cycles,
            "callgrind_instr_per_call_by_function": shares,
        },
    }
