"""The error coordinates of the Lyapunov functions, and the law re-composed over them.

The paper's argument lives in the coordinates rho = (xe, ye, ue, alpha_ve, re,
S1, S2) and F_i - F_i_hat. Here each is a SymPy symbol, mapped to the law's
value on the raw signals by :meth:`Coords.to_raw`. The law's quantities the
Lyapunov chain needs (T1, T2, the adaptive laws, Q2, E) are built over these
symbols by calling :mod:`symbolic.law`'s own functions, never retyped;
:mod:`.anchors` proves each of them identical to what law_quantities (and so
codegen) computes from the raw signals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from symbolic import law as L
from symbolic.signals import Signals

from .setting import GENERIC_RATES, PROOF, ProofConfig

__all__ = ["Coords", "RhoLaw", "rho_law", "LATEX_NAMES"]


def _r(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class Coords:
    """Symbols of the error coordinates and of the few intermediate quantities the chain names."""

    xe: sp.Symbol = _r("xe")
    ye: sp.Symbol = _r("ye")
    ue: sp.Symbol = _r("ue")
    alpha_ve: sp.Symbol = _r("alpha_ve")
    re: sp.Symbol = _r("re")
    S1: sp.Symbol = _r("S1")
    S2: sp.Symbol = _r("S2")
    vp: sp.Symbol = sp.Symbol("vp", positive=True)
    sin_e: sp.Symbol = _r("sin_e")
    cos_e: sp.Symbol = _r("cos_e")
    vp_dot: sp.Symbol = _r("vp_dot")
    psi_d_dot: sp.Symbol = _r("psi_d_dot")
    Q1: sp.Symbol = _r("Q1")
    xe_dot: sp.Symbol = _r("xe_dot")  # the law's xe_dot (from measured rates)
    Q2_dot: sp.Symbol = _r("Q2_dot")  # the law's Q2_dot (certainty equivalent, or true F2 under that assumption)
    Q2_dot_true: sp.Symbol = _r("Q2_dot_true")  # d Q2/dt along the closed loop
    rd_dot: sp.Symbol = _r("rd_dot")  # d rd/dt along the closed loop
    F1: sp.Symbol = _r("F1")
    F2: sp.Symbol = _r("F2")
    F3: sp.Symbol = _r("F3")
    F1_dot: sp.Symbol = _r("F1_dot")
    F2_dot: sp.Symbol = _r("F2_dot")
    F3_dot: sp.Symbol = _r("F3_dot")

    @property
    def F(self) -> tuple[sp.Symbol, sp.Symbol, sp.Symbol]:
        return (self.F1, self.F2, self.F3)

    @property
    def F_dot(self) -> tuple[sp.Symbol, sp.Symbol, sp.Symbol]:
        return (self.F1_dot, self.F2_dot, self.F3_dot)

    def to_raw(self, q: L.LawQuantities) -> dict[sp.Symbol, Any]:
        """Coordinate -> the law's expression on the raw signals (lumped terms stay symbols)."""
        return {
            self.xe: q.xe,
            self.ye: q.ye,
            self.ue: q.ue,
            self.alpha_ve: q.alpha_ve,
            self.re: q.re,
            self.S1: q.S1,
            self.S2: q.S2,
            self.vp: q.vp,
            self.sin_e: q.sin_e,
            self.cos_e: q.cos_e,
            self.vp_dot: q.vp_dot,
            self.psi_d_dot: q.psi_d_dot,
            self.Q1: q.Q1,
            self.xe_dot: q.xe_dot,
            self.Q2_dot: q.Q2_dot,
        }


@dataclass(frozen=True)
class RhoLaw:
    """The law's quantities over the coordinates (from symbolic.law's functions)."""

    E: Any
    F1_hat_dot: Any
    F2_hat_dot: Any
    F3_hat_dot: Any
    Q2: Any
    S1: Any  # S1 (15) from its ingredients, for the anchor
    S2: Any  # S2 (35) from its ingredients, for the anchor and (38)
    switch1: Any  # sgn(S1), or the boundary layer
    switch2: Any
    T1_generic: Any  # T1 (21) with a generic F1_hat_dot
    T2_generic: Any  # T2 (41) with a generic F3_hat_dot and the law's Q2_dot symbol
    T1: Any
    T2: Any


def rho_law(pcfg: ProofConfig, c: Coords, s: Signals) -> RhoLaw:
    """Call the law's small functions on the coordinates, wired as law_quantities wires them."""
    p, g, o = pcfg.vehicle, pcfg.gains, pcfg.options
    E = L.E(PROOF, c.xe, c.ye)
    F1d = L.F1_hat_dot(g, c.ue, c.S1)
    Q2 = L.Q2(p.m22, p.m33, c.alpha_ve, c.vp, c.cos_e)
    F2d = L.F2_hat_dot(g, o, c.alpha_ve, c.vp, c.cos_e, c.S2)
    F3d = L.F3_hat_dot(g, c.re, c.S2)
    gen = {k: v for k, v in GENERIC_RATES.items()}

    def T1(F1_hat_dot: Any) -> Any:
        return L.T1(PROOF, g, o, p.m11, s.F1_hat, s.tau_u, F1_hat_dot, c.xe_dot, c.ue, c.S1)

    def T2(F3_hat_dot: Any) -> Any:
        return L.T2(PROOF, g, o, p.m33, s.F3_hat, s.tau_r, F3_hat_dot, c.re, c.Q2_dot, c.S2)

    return RhoLaw(
        E=E,
        F1_hat_dot=F1d,
        F2_hat_dot=F2d,
        F3_hat_dot=F3d,
        Q2=Q2,
        S1=L.S1(g, p.m11, c.ue, s.F1_hat, s.tau_u, c.xe),
        S2=L.S2(g, p.m33, c.re, s.F3_hat, s.tau_r, Q2),
        switch1=L.switch(PROOF, o, c.S1),
        switch2=L.switch(PROOF, o, c.S2),
        T1_generic=T1(gen["F1_hat"]),
        T2_generic=T2(gen["F3_hat"]),
        T1=T1(F1d),
        T2=T2(F3d),
    )


#: LaTeX for the symbols of the report.
LATEX_NAMES = {
    _r("xe"): "x_e",
    _r("ye"): "y_e",
    _r("ue"): "u_e",
    _r("alpha_ve"): r"\alpha_{ve}",
    _r("re"): "r_e",
    _r("S1"): "S_1",
    _r("S2"): "S_2",
    sp.Symbol("vp", positive=True): "v_p",
    _r("sin_e"): r"\sin\psi_e",
    _r("cos_e"): r"\cos\psi_e",
    _r("vp_dot"): r"\dot v_p",
    _r("psi_d_dot"): r"\dot\psi_d",
    _r("Q1"): "Q_1",
    _r("xe_dot"): r"\dot x_e",
    _r("Q2_dot"): r"\dot Q_2",
    _r("Q2_dot_true"): r"\dot Q_2^{\mathrm{true}}",
    _r("rd_dot"): r"\dot r_d",
    _r("F1"): "F_1",
    _r("F2"): "F_2",
    _r("F3"): "F_3",
    _r("F1_dot"): r"\dot F_1",
    _r("F2_dot"): r"\dot F_2",
    _r("F3_dot"): r"\dot F_3",
    _r("F1_hat"): r"\hat F_1",
    _r("F2_hat"): r"\hat F_2",
    _r("F3_hat"): r"\hat F_3",
    _r("F1_hat_dot"): r"\dot{\hat F}_1",
    _r("F2_hat_dot"): r"\dot{\hat F}_2",
    _r("F3_hat_dot"): r"\dot{\hat F}_3",
    _r("tau_u"): r"\tau_u",
    _r("tau_r"): r"\tau_r",
    _r("T1"): "T_1",
    _r("T2"): "T_2",
    _r("xd_dddot"): r"\dddot x_d",
    _r("yd_dddot"): r"\dddot y_d",
}
