"""The peer code generator for the benchmarks: the step emitted by SymPy's own cse + C99 printer.

What a user would do instead of CasADi: build the SymPy form of the law
(:func:`symbolic.law.law_quantities` over the SymPy backend, the very
expressions the proof uses), form the explicit-Euler step as
``uuv_dsmc_step`` does, run :func:`sympy.cse` over the five outputs and print
each assignment with :class:`sympy.printing.c.C99CodePrinter`. The result is
wrapped into a C function with CasADi's calling convention and the same
inputs and outputs as ``uuv_dsmc_step``, so one timing driver calls both.

Only the law without guards: with guards the SymPy form carries Piecewise
branches (floors, anti-windup, clamps) that SymPy's printers expand into
nested ternaries far larger than the law; the comparison is like for like
against our C for ``cfg.with_options(guards=False)``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import sympy as sp
from sympy.printing.c import C99CodePrinter

from symbolic import guards
from symbolic.backend import SYMPY
from symbolic.config import Config
from symbolic.law import law_quantities
from symbolic.signals import CTRL, CTRL_DOT, ETA, NU, REF, Signals

__all__ = ["PeerSource", "sympy_peer_source"]

_GROUPS = (("eta", ETA), ("nu", NU), ("ctrl", CTRL), ("ref", REF), ("dt", ("dt",)))


@dataclass(frozen=True)
class PeerSource:
    name: str
    c_text: str
    count_ops: int  # sympy.count_ops over the cse assignments and the reduced outputs
    op_histogram: dict[str, int]  # count_ops(visual=True) by operation
    n_cse: int  # number of cse assignments


def sympy_peer_source(cfg: Config, name: str = "sympy_step") -> PeerSource:
    """C source of ``int NAME(const double **arg, double **res, int *iw, double *w, int mem)``."""
    if cfg.options.guards:
        raise ValueError("the SymPy peer is the law without guards: pass cfg.with_options(guards=False)")
    s = Signals.sympy()
    q = law_quantities(SYMPY, cfg, s).as_dict()
    dt = sp.Symbol("dt", real=True)
    ctrl = [getattr(s, n) for n in CTRL]
    outs = list(guards.euler_step(SYMPY, cfg.options, ctrl, [q[n] for n in CTRL_DOT], dt))  # no clamp without guards
    if any(sp.sympify(o).has(sp.Piecewise) for o in outs):
        raise ValueError("the law without guards should have no Piecewise")

    repl, reduced = sp.cse(outs, symbols=sp.numbered_symbols("cse"))
    exprs = [e for _, e in repl] + list(reduced)
    n_ops = int(sp.count_ops(exprs))
    hist: Counter[str] = Counter()
    for e in exprs:
        v = sp.count_ops(e, visual=True)
        for sym, k in v.as_coefficients_dict().items() if v != 0 else ():
            hist[str(sym)] += int(k)

    pr = C99CodePrinter()
    lines = [
        "/* SymPy peer of uuv_dsmc_step (guards off): sympy.cse + C99CodePrinter, written by",
        f" * validation/bench/sympy_peer.py with SymPy {sp.__version__}, for the benchmarks only. */",
        "#include <math.h>",
        "",
        f"int {name}(const double **arg, double **res, int *iw, double *w, int mem)",
        "{",
        "    (void)iw; (void)w; (void)mem;",
    ]
    for i, (_, names) in enumerate(_GROUPS):
        for j, n in enumerate(names):
            lines.append(f"    const double {n} = arg[{i}][{j}];")
    for sym, e in repl:
        lines.append(f"    const double {sym} = {pr.doprint(e)};")
    for k, e in enumerate(reduced):
        lines.append(f"    const double out{k} = {pr.doprint(e)};")
    for k in range(5):
        lines.append(f"    res[0][{k}] = out{k};")
    lines += ["    res[1][0] = out0;", "    res[1][1] = out1;", "    return 0;", "}", ""]
    return PeerSource(name, "\n".join(lines), n_ops, dict(sorted(hist.items())), len(repl))
