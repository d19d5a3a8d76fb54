"""The proof is about the code: every quantity it re-composes equals law_quantities' own.

:mod:`.coords` builds T1, T2, the adaptive laws, Q2, S1, S2 and E over the
error coordinates with symbolic.law's functions. Here each is mapped back to
the raw signals and compared with what law_quantities (which codegen calls)
returns, for every law build the chain uses (variant x Q2_dot assumption).
The error dynamics are proved once, on the default build; the coordinates they
are about must therefore be the same expressions in every build.
"""

from __future__ import annotations

from typing import Any

from symbolic import law as L

from .checks import Check, reduce_raw, timed
from .coords import Coords, rho_law
from .setting import ProofConfig

__all__ = ["anchor_checks", "SHARED"]

#: Law quantities the error dynamics are proved for; identical in every build.
SHARED = ("xe", "ye", "E", "ue", "alpha_ve", "rd", "re", "Q1", "Q2", "S1", "S2", "xe_dot", "vp", "cos_e", "sin_e")


def _same(a: Any, b: Any) -> tuple[bool, Any]:
    if a == b:
        return True, 0
    res = reduce_raw(a - b)
    return res == 0, res


def anchor_checks(
    pcfg: ProofConfig, c: Coords, s: Any, q: L.LawQuantities, q_ref: L.LawQuantities, label: str
) -> list[Check]:
    """Re-composed quantities of ``pcfg``'s variant == ``q``; shared coordinates of ``q`` == ``q_ref``'s."""
    rl = rho_law(pcfg, c, s)
    raw = c.to_raw(q)
    pairs = {
        "E": (rl.E, q.E),
        "S1 (15)": (rl.S1, q.S1),
        "S2 (35)": (rl.S2, q.S2),
        "Q2": (rl.Q2, q.Q2),
        "F1_hat_dot (23)": (rl.F1_hat_dot, q.F1_hat_dot),
        "F2_hat_dot (31)": (rl.F2_hat_dot, q.F2_hat_dot),
        "F3_hat_dot (43)": (rl.F3_hat_dot, q.F3_hat_dot),
        "T1 (21)": (rl.T1, q.T1),
        "T2 (41)": (rl.T2, q.T2),
    }
    out = []
    for name, (rho_expr, law_expr) in pairs.items():
        (ok, res), sec = timed(lambda: _same(rho_expr.xreplace(raw), law_expr))
        out.append(
            Check(
                "anchor",
                f"{name} re-composed == law_quantities ({label})",
                name,
                ok,
                res,
                True,
                sec,
                label,
                "coordinates -> law's raw expressions",
            )
        )
    for name in SHARED:
        (ok, res), sec = timed(lambda: _same(getattr(q, name), getattr(q_ref, name)))
        out.append(
            Check(
                "anchor",
                f"{name} identical to the default build's ({label})",
                name,
                ok,
                res,
                True,
                sec,
                label,
                "structural",
            )
        )
    return out
