"""Operation counts: CasADi SX operations of our step (guards on, off), SymPy count_ops of the peer."""

from __future__ import annotations

import casadi as ca

from .report import Row


def casadi_op_histogram(f: ca.Function) -> dict[str, int]:
    """Operations of a CasADi Function (instructions without input loads, constants, outputs), by kind."""
    names = {}
    for n in dir(ca):
        if n.startswith("OP_"):
            names.setdefault(getattr(ca, n), n[3:])
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    hist: dict[str, int] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op not in skip:
            hist[names.get(op, str(op))] = hist.get(names.get(op, str(op)), 0) + 1
    return dict(sorted(hist.items()))


def op_count_rows(functions: dict[str, ca.Function], hists: dict[str, dict[str, int]], peer) -> list[Row]:
    """'operation counts': ``hists`` are casadi_op_histogram of ``functions`` ('default', 'noguards')."""
    ops = {k: sum(h.values()) for k, h in hists.items()}
    group = "operation counts"
    return [
        Row("ops_casadi", group, "our step, CasADi SX operations (guards on)", ops["default"], "ops", ratio=1.0,
            note=f"{functions['default'].n_instructions()} SX instructions incl. input loads, constants, outputs"),
        Row("ops_casadi_noguards", group, "our step, CasADi SX operations (guards off)", ops["noguards"], "ops",
            ratio=ops["noguards"] / ops["default"], note=f"{functions['noguards'].n_instructions()} SX instructions"),
        Row("ops_sympy_peer", group, "SymPy peer, count_ops after cse (guards off)", peer.count_ops, "ops",
            ratio=peer.count_ops / ops["default"], note=f"{peer.n_cse} cse assignments; a*b*c counts 2"),
    ]  # fmt: skip
