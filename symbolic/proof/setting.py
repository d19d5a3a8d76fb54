"""The proof's setting: backend, symbolic configuration, raw closed loop, lumped terms.

The law is evaluated by :func:`symbolic.law.law_quantities` itself, over a
SymPy backend whose only difference is that ``sign`` is an undefined function
``sgn`` (so the proof can use S sgn(S) = |S| explicitly, and a wrong use of it
shows), and with every gain and mass a positive symbol, so one proof covers
all positive gains and no floating-point coefficient has to cancel.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable

import sympy as sp

from symbolic import law as L
from symbolic import model
from symbolic.backend import SYMPY, Backend
from symbolic.config import Config, Options
from symbolic.signals import Signals

__all__ = [
    "sgn",
    "PROOF",
    "SymbolicVehicle",
    "SymbolicGains",
    "ProofConfig",
    "proof_config",
    "proof_options",
    "numeric_values",
    "RawLoop",
    "raw_loop",
    "law_build",
    "GENERIC_RATES",
    "lumped_F1",
    "lumped_F2",
    "lumped_F3",
]

#: sgn(S): the switching function of (21), (41) as an opaque function; the proof uses S sgn(S) = |S|.
sgn = sp.Function("sgn", real=True)


class _ProofBackend(type(SYMPY)):  # type: ignore[misc]
    """SymPy with sign -> sgn; everything else (and time_derivative) is the project's SymPy backend."""

    name = "proof"

    @staticmethod
    def sign(x: Any) -> Any:
        return sgn(x)


PROOF = _ProofBackend()


def _pos(name: str) -> sp.Symbol:
    return sp.Symbol(name, positive=True)


@dataclass(frozen=True)
class SymbolicVehicle:
    """VehicleParams with symbols: masses positive, hydrodynamic derivatives nonpositive."""

    m11: Any = _pos("m11")
    m22: Any = _pos("m22")
    m33: Any = _pos("m33")
    X_u: Any = sp.Symbol("X_u", nonpositive=True)
    X_uu: Any = sp.Symbol("X_uu", nonpositive=True)
    Y_v: Any = sp.Symbol("Y_v", nonpositive=True)
    Y_vv: Any = sp.Symbol("Y_vv", nonpositive=True)
    N_r: Any = sp.Symbol("N_r", nonpositive=True)
    N_rr: Any = sp.Symbol("N_rr", nonpositive=True)


@dataclass(frozen=True)
class SymbolicGains:
    """Gains with positive symbols, the sign condition of Theorem 1 (adaptation gains gamma_i included)."""

    k1: Any = _pos("k1")
    k2: Any = _pos("k2")
    k3: Any = _pos("k3")
    c1: Any = _pos("c1")
    c2: Any = _pos("c2")
    ks1: Any = _pos("ks1")
    ks2: Any = _pos("ks2")
    ws1: Any = _pos("ws1")
    ws2: Any = _pos("ws2")
    gamma1: Any = _pos("gamma1")
    gamma2: Any = _pos("gamma2")
    gamma3: Any = _pos("gamma3")


@dataclass(frozen=True)
class ProofConfig:
    """Duck-typed :class:`symbolic.config.Config`: what law_quantities and model read."""

    vehicle: SymbolicVehicle
    gains: SymbolicGains
    options: Options


def proof_options(opts: Options, variant: str | None = None) -> Options:
    """``opts`` with the guards off (if the law has them) and the given variant.

    The guards (floors, saturation) are inactive in the region the proof
    concerns; switched off, law_quantities is the paper's law exactly.
    """
    changes: dict[str, Any] = {}
    names = {f.name for f in dataclasses.fields(opts)}
    if "guards" in names:
        changes["guards"] = False
    if variant is not None:
        changes["variant"] = variant
    return dataclasses.replace(opts, **changes)


def proof_config(cfg: Config | None = None, variant: str | None = None) -> ProofConfig:
    """Symbolic vehicle and gains; switching/boundary layer from ``cfg``; guards off."""
    cfg = cfg or Config()
    return ProofConfig(SymbolicVehicle(), SymbolicGains(), proof_options(cfg.options, variant))


def numeric_values(cfg: Config) -> dict[sp.Symbol, sp.Rational]:
    """symbol -> the configured number, as the exact rational of the double the C uses."""
    v, g = SymbolicVehicle(), SymbolicGains()
    out = {getattr(g, f.name): sp.Rational(getattr(cfg.gains, f.name)) for f in dataclasses.fields(g)}
    for name in ("m11", "m22", "m33"):
        out[getattr(v, name)] = sp.Rational(getattr(cfg.vehicle, name))
    for f in dataclasses.fields(v):
        if f.name not in ("m11", "m22", "m33"):
            out[getattr(v, f.name)] = sp.Rational(getattr(cfg.vehicle, f.name))
    return out


def _real(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class RawLoop:
    """The closed loop on the raw signals: every signal's true rate.

    Plant rates are model (1) with disturbances ``tau_w``; the reference
    moves with its next derivative (``ref3`` is the third, which only the
    plant-side lumped term F3 needs); the controller state moves with
    ``ctrl_rates``, generic symbols T1, T2, F1_hat_dot, ... unless the law's
    are substituted. ``tau_w`` moves with ``tau_w_dot``.
    """

    s: Signals
    tau_w: tuple[sp.Symbol, sp.Symbol, sp.Symbol]
    tau_w_dot: tuple[sp.Symbol, sp.Symbol, sp.Symbol]
    ref3: tuple[sp.Symbol, sp.Symbol]
    ctrl_rates: dict[str, Any]
    rates: dict[Any, Any]

    def D(self, expr: Any) -> Any:
        """Total time derivative along the closed loop."""
        return PROOF.time_derivative(expr, self.rates)


#: Generic controller-state rates: the inputs' rates T1, T2 ("dynamical" sliding mode) and the adaptive laws.
GENERIC_RATES = {
    "tau_u": _real("T1"),
    "tau_r": _real("T2"),
    "F1_hat": _real("F1_hat_dot"),
    "F2_hat": _real("F2_hat_dot"),
    "F3_hat": _real("F3_hat_dot"),
}


def raw_loop(pcfg: ProofConfig, s: Signals | None = None, ctrl_rates: dict[str, Any] | None = None) -> RawLoop:
    """The raw closed loop; ``ctrl_rates`` maps controller-state names to rates (generic by default)."""
    s = s or Signals.sympy()
    tau_w = tuple(_real(f"tau_w{i}") for i in (1, 2, 3))
    tau_w_dot = tuple(_real(f"tau_w{i}_dot") for i in (1, 2, 3))
    ref3 = (_real("xd_dddot"), _real("yd_dddot"))
    ctrl = dict(GENERIC_RATES if ctrl_rates is None else ctrl_rates)
    kin = model.kinematics(PROOF, s.psi, s.u, s.v, s.r)
    dyn = model.dynamics(PROOF, pcfg.vehicle, s.u, s.v, s.r, s.tau_u, s.tau_r, tau_w)
    rates: dict[Any, Any] = {
        s.x: kin[0],
        s.y: kin[1],
        s.psi: kin[2],
        s.u: dyn[0],
        s.v: dyn[1],
        s.r: dyn[2],
        s.xd: s.xd_dot,
        s.yd: s.yd_dot,
        s.xd_dot: s.xd_ddot,
        s.yd_dot: s.yd_ddot,
        s.xd_ddot: ref3[0],
        s.yd_ddot: ref3[1],
    }
    for name, rate in ctrl.items():
        rates[getattr(s, name)] = rate
    rates.update(zip(tau_w, tau_w_dot))
    return RawLoop(s, tau_w, tau_w_dot, ref3, ctrl, rates)  # type: ignore[arg-type]


def law_build(pcfg: ProofConfig, s: Signals, F2: Any = None) -> L.LawQuantities:
    """law_quantities over the proof backend; with ``F2``, Q2_dot uses the true sway acceleration F2/m22."""
    v_dot = None if F2 is None else F2 / pcfg.vehicle.m22
    return L.law_quantities(PROOF, pcfg, s, v_dot=v_dot)  # type: ignore[arg-type]


def lumped_F1(bk: Backend, p: Any, s: Signals, tau_w: Any, q: L.LawQuantities, D: Callable[[Any], Any]) -> Any:
    """F1 = m22 v r - d11 u + tau_w1 - m11 ud_dot, below (13), ud_dot = ``D(q.ud)`` along the closed loop.

    The one definition of the lumped terms, over any backend: ``p`` the vehicle
    (symbols or numbers), ``tau_w`` the disturbances, ``D`` the total time
    derivative along the closed loop (:meth:`RawLoop.D` for the proof, AD in
    :mod:`.numeric`).
    """
    return p.m22 * s.v * s.r - model.d11(bk, p, s.u) * s.u + tau_w[0] - p.m11 * D(q.ud)


def lumped_F2(bk: Backend, p: Any, s: Signals, tau_w: Any) -> Any:
    """F2 = -m11 u r - d22 v + tau_w2, below (25): m22 v_dot exactly."""
    return -p.m11 * s.u * s.r - model.d22(bk, p, s.v) * s.v + tau_w[1]


def lumped_F3(
    bk: Backend,
    p: Any,
    s: Signals,
    tau_w: Any,
    q: L.LawQuantities,
    D: Callable[[Any], Any] | None = None,
    rd_dot: Any = None,
) -> Any:
    """F3 = (m11 - m22) u v - d33 r + tau_w3 - m33 rd_dot, below (38); rd_dot = ``D(q.rd)`` unless given."""
    if rd_dot is None:
        if D is None:
            raise TypeError("lumped_F3 needs the closed loop's derivative D or rd_dot")
        rd_dot = D(q.rd)
    return (p.m11 - p.m22) * s.u * s.v - model.d33(bk, p, s.r) * s.r + tau_w[2] - p.m33 * rd_dot
