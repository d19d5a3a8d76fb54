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


def _symforce_ops_row(sfp, unavailable: str, ref_ops: int) -> Row:
    """SymForce's own 'Total ops' of the generated function, and where the header came from."""
    what = "SymForce peer, its 'Total ops' of the generated function (guards off)"
    if sfp is None:
        return Row("ops_symforce_peer", "operation counts", what, None, "ops", note=f"n/a ({unavailable})")
    made = (
        f"header from the build folder's cache (law hash {sfp.law_hash[:12]})"
        if sfp.cached
        else f"law built and generated in {sfp.generate_seconds:.1f} s"
    )
    return Row(
        "ops_symforce_peer",
        "operation counts",
        what,
        sfp.total_ops,
        "ops",
        ratio=sfp.total_ops / ref_ops,
        note=f"{made}; {sfp.n_pow_source} std::pow in its C++",
    )


def op_count_rows(
    functions: dict[str, ca.Function], hists: dict[str, dict[str, int]], peer, sfp=None, sf_unavailable: str = ""
) -> list[Row]:
    """'operation counts': ``hists`` are casadi_op_histogram of ``functions`` ('default', 'noguards'); the peers'.

    ``sfp`` is the SymForce peer (symforce_peer.SymforcePeer) or None, then ``sf_unavailable`` says why.
    """
    ops = {k: sum(h.values()) for k, h in hists.items()}
    group = "operation counts"
    return [
        Row(
            "ops_casadi",
            group,
            "our step, CasADi SX operations (guards on)",
            ops["default"],
            "ops",
            ratio=1.0,
            note=f"{functions['default'].n_instructions()} SX instructions incl. input loads, constants, outputs",
        ),
        Row(
            "ops_casadi_noguards",
            group,
            "our step, CasADi SX operations (guards off)",
            ops["noguards"],
            "ops",
            ratio=ops["noguards"] / ops["default"],
            note=f"{functions['noguards'].n_instructions()} SX instructions",
        ),
        Row(
            "ops_sympy_peer",
            group,
            "SymPy peer, count_ops after cse (guards off)",
            peer.count_ops,
            "ops",
            ratio=peer.count_ops / ops["default"],
            note=f"{peer.n_cse} cse assignments; a*b*c counts 2",
        ),
        _symforce_ops_row(sfp, sf_unavailable, ops["default"]),
    ]
