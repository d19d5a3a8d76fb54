"""Well-posedness and implementability, by computation.

1. Every quantity the controller computes uses only measured signals and its
   own state: no lumped term, no disturbance, no acceleration, no third
   reference derivative (law_quantities would have raised UnavailableRate for
   a missing rate; here the free symbols of every emitted output are checked).
2. Each lumped term as the paper defines it, differentiated along the real
   closed loop, is tested for dependence on the inputs tau_u, tau_r.
3. Where one depends on them (F3), the real input gains of the error dynamics
   are derived (:mod:`symbolic.wellposed`, over any backend), compared with
   closed forms, and where the yaw gain vanishes or changes sign is settled.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from symbolic import wellposed as W
from symbolic.signals import CTRL, CTRL_DOT, DIAG, ETA, NU, REF, Signals

from .checks import Check, reduce_raw, timed
from .coords import Coords
from .setting import PROOF, ProofConfig, law_build, lumped_F1, lumped_F2, lumped_F3, raw_loop

__all__ = ["WellPosedness", "well_posedness", "yaw_gain_closed_form", "cross_gain_closed_form"]


def yaw_gain_closed_form(pcfg: ProofConfig, c: Coords) -> Any:
    """m33 d(re_dot)/d(tau_r) over the coordinates: 1 - d rd/d r (+ gamma2/m22 with the corrected F2 law).

    d rd/d r = -(d Q1/d r)/(vp cos psi_e) and d Q1/d r = -k2 xe/E (Q1 is the rate
    of k2 ye/E, and d(ye)/d(psi) = -xe, d(xe)/d(psi) = ye); the corrected F2 law
    adds d rd/d F2_hat * d F2_hat_dot/d tau_r = -(1/(m22 vp cos)) (gamma2 vp cos/m33).
    """
    g, p = pcfg.gains, pcfg.vehicle
    E = sp.sqrt(1 + c.xe**2 + c.ye**2)
    extra = g.gamma2 / p.m22 if pcfg.options.variant == "corrected" else 0
    return 1 - g.k2 * c.xe / (E * c.vp * c.cos_e) + extra


def cross_gain_closed_form(pcfg: ProofConfig, c: Coords) -> Any:
    """d(re_dot)/d(tau_u) = -(d rd/d u)/m11, d rd/d u = k2 xe ye/(E^3 vp cos psi_e)."""
    g, p = pcfg.gains, pcfg.vehicle
    E = sp.sqrt(1 + c.xe**2 + c.ye**2)
    return -g.k2 * c.xe * c.ye / (p.m11 * E**3 * c.vp * c.cos_e)


@dataclass
class WellPosedness:
    checks: list[Check]
    findings: dict[str, Any] = field(default_factory=dict)


def _check(
    eq: str,
    title: str,
    ok: bool,
    residual: Any = 0,
    sec: float = 0.0,
    config: str = "",
    method: str = "",
    must: bool = True,
    notes: list[str] | None = None,
) -> Check:
    return Check(eq, title, title, ok, residual, must, sec, config, method, notes or [])


def well_posedness(pcfgs: dict[str, ProofConfig], c: Coords) -> WellPosedness:
    """Run the checks for each variant's proof configuration (``{"paper": ..., "corrected": ...}``)."""
    s = Signals.sympy()
    measured = {getattr(s, n) for n in ETA + NU + CTRL + REF}
    params = set()
    for pc in pcfgs.values():
        params |= {getattr(pc.gains, f) for f in vars(type(pc.gains))["__dataclass_fields__"]}
        params |= {getattr(pc.vehicle, f) for f in vars(type(pc.vehicle))["__dataclass_fields__"]}
    out: list[Check] = []
    findings: dict[str, Any] = {"measured": sorted(n for n in ETA + NU + CTRL + REF)}
    for variant, pcfg in pcfgs.items():
        q = law_build(pcfg, s)
        used: set[Any] = set()
        for name in CTRL_DOT + DIAG:
            used |= sp.sympify(getattr(q, name)).free_symbols
        extra = used - measured - params
        out.append(
            _check(
                "W1",
                f"every emitted output ({len(CTRL_DOT + DIAG)}) reads only measured signals and controller state",
                not extra,
                sorted(map(str, extra)) or 0,
                config=variant,
                method="free symbols of law_quantities over the measured rates",
            )
        )
        # The domain of the identities: what the emitted law divides by.
        bases = {p_.base for n in CTRL_DOT for p_ in sp.sympify(getattr(q, n)).atoms(sp.Pow) if p_.exp.is_negative}
        known = {q.vp**2: "vp", q.cos_e: "cos(psi_e)", q.E**2: "E (>= 1)"}
        known.update({m_: str(m_) for m_ in (pcfg.vehicle.m11, pcfg.vehicle.m22, pcfg.vehicle.m33)})
        other = [b for b in bases if b not in known]
        findings.setdefault("divisors", {})[variant] = sorted(known[b] for b in bases if b in known)
        out.append(
            _check(
                "W6",
                "the emitted law divides only by vp, cos(psi_e), E and the masses: the identities hold "
                "wherever vp != 0 and cos(psi_e) != 0",
                not other,
                [str(b) for b in other] or 0,
                config=variant,
                method="negative powers in law_quantities' outputs",
            )
        )
        q_true = law_build(pcfg, s, F2=c.F2)
        needs = q_true.T2.has(c.F2)
        out.append(
            _check(
                "W1",
                "T2 (41) with the true Q2_dot needs the unknown F2 (the paper's law is not implementable as printed)",
                needs,
                config=variant,
                method="free symbols",
                must=True,
            )
        )

        rates = {"tau_u": q.T1, "tau_r": q.T2, "F1_hat": q.F1_hat_dot, "F2_hat": q.F2_hat_dot, "F3_hat": q.F3_hat_dot}
        loop = raw_loop(pcfg, s, rates)
        p, tw = pcfg.vehicle, loop.tau_w
        F = {
            "F1": lumped_F1(PROOF, p, s, tw, q, loop.D),
            "F2": lumped_F2(PROOF, p, s, tw),
            "F3": lumped_F3(PROOF, p, s, tw, q, loop.D),
        }
        out.append(
            _check(
                "W1",
                "F3 needs the reference's third derivative (xd_dddot, yd_dddot); F1 and no emitted output do",
                F["F3"].has(*loop.ref3)
                and not F["F1"].has(*loop.ref3)
                and not any(sp.sympify(getattr(q, n)).has(*loop.ref3) for n in CTRL_DOT + DIAG),
                config=variant,
                method="free symbols",
            )
        )
        dep: dict[str, dict[str, Any]] = {}
        for name, Fi in F.items():
            dep[name] = {}
            for tau in (s.tau_u, s.tau_r):
                d, sec = timed(lambda: reduce_raw(sp.diff(Fi, tau)))
                dep[name][tau.name] = d
            free = all(v == 0 for v in dep[name].values())
            out.append(
                _check(
                    "W2",
                    f"{name} as defined in the paper is independent of tau_u, tau_r",
                    free,
                    0 if free else "depends on " + ", ".join(k for k, v in dep[name].items() if v != 0),
                    config=variant,
                    method="d F/d tau on the closed loop with the law's rates",
                    must=name != "F3",
                )
            )
        raw = c.to_raw(q)
        closed_rr = (yaw_gain_closed_form(pcfg, c) - 1) * 1  # d F3 / d tau_r = m33 * gain - 1
        r1 = reduce_raw(sp.diff(F["F3"], s.tau_r) - closed_rr.xreplace(raw))
        closed_ru = pcfg.vehicle.m33 * cross_gain_closed_form(pcfg, c)
        r2 = reduce_raw(sp.diff(F["F3"], s.tau_u) - closed_ru.xreplace(raw))
        out.append(
            _check(
                "W3",
                "dF3/dtau_r = -d rd/d r (+ gamma2/m22 corrected) = -k2 xe/(E vp cos psi_e) (+gamma2/m22)",
                r1 == 0,
                r1,
                config=variant,
                method="raw closed loop vs closed form",
            )
        )
        out.append(
            _check(
                "W3",
                "dF3/dtau_u = -m33 k2 xe ye/(m11 E^3 vp cos psi_e)",
                r2 == 0,
                r2,
                config=variant,
                method="raw closed loop vs closed form",
            )
        )

        g_ratio, sec = timed(lambda: W.yaw_input_gain_ratio(PROOF, pcfg, s))  # type: ignore[arg-type]
        r3 = reduce_raw(g_ratio - yaw_gain_closed_form(pcfg, c).xreplace(raw))
        out.append(
            _check(
                "W3",
                "symbolic.wellposed.yaw_input_gain_ratio == 1 - k2 xe/(E vp cos psi_e) (+gamma2/m22)",
                r3 == 0,
                r3,
                sec,
                variant,
                "the backend function vs the closed form",
            )
        )
        r3b = reduce_raw(g_ratio - (1 + sp.diff(F["F3"], s.tau_r)))
        out.append(
            _check(
                "W3",
                "yaw_input_gain_ratio == 1 + dF3/dtau_r (the tau_r coefficient of (F3 + tau_r))",
                r3b == 0,
                r3b,
                config=variant,
                method="two derivations agree",
            )
        )
        r4 = reduce_raw(W.yaw_cross_gain(PROOF, pcfg, s) - cross_gain_closed_form(pcfg, c).xreplace(raw))  # type: ignore[arg-type]
        out.append(
            _check(
                "W3",
                "symbolic.wellposed.yaw_cross_gain == -k2 xe ye/(m11 E^3 vp cos psi_e)",
                r4 == 0,
                r4,
                config=variant,
                method="the backend function vs the closed form",
            )
        )
        if hasattr(q, "yaw_gain"):
            r5 = reduce_raw(q.yaw_gain - g_ratio)
            notes = []
            if r5 != 0 and reduce_raw(q.yaw_gain - g_ratio + pcfg.gains.gamma2 / pcfg.vehicle.m22) == 0:
                notes = [
                    "law yaw_gain = real ratio - gamma2/m22 exactly: it omits the F2_hat_dot path of the corrected "
                    "law; the status bit should use symbolic.wellposed.yaw_input_gain_ratio"
                ]
                r5 = -pcfg.gains.gamma2 / pcfg.vehicle.m22
            out.append(
                _check(
                    "W4",
                    "law_quantities' yaw_gain (1 - d rd/d r, for the status bit) equals the real ratio",
                    r5 == 0,
                    r5,
                    config=variant,
                    method="law field vs symbolic.wellposed",
                    must=False,
                    notes=notes,
                )
            )

        # The lumped-constant assumption against the dynamic controller: rates of F contain inputs.
        T2 = sp.Symbol("T2", real=True)
        gen = raw_loop(pcfg, s, {**rates, "tau_r": T2})
        only_tau_r = all(not sp.sympify(v).has(T2) for k, v in gen.rates.items() if k != s.tau_r)
        dF3_dT2 = PROOF.time_derivative(lumped_F3(PROOF, p, s, gen.tau_w, q, gen.D), {s.tau_r: 1})
        out.append(
            _check(
                "W5",
                "T2 enters the closed loop only as tau_r's rate, so dF3_dot/dT2 = dF3/dtau_r != 0",
                only_tau_r and reduce_raw(dF3_dT2 - closed_rr.xreplace(raw)) == 0,
                config=variant,
                method="rates scanned; chain rule",
            )
        )
        D2 = loop.D(F["F2"])
        d2 = (
            reduce_raw(sp.diff(D2, s.tau_u) + s.r),
            reduce_raw(sp.diff(D2, s.tau_r) + pcfg.vehicle.m11 * s.u / pcfg.vehicle.m33),
        )
        out.append(
            _check(
                "W5",
                "F2_dot = ... - r tau_u - (m11 u/m33) tau_r: F2 moves with the inputs",
                d2 == (0, 0),
                config=variant,
                method="raw closed loop",
            )
        )
        findings[variant] = {
            "dependence": dep,
            "yaw_gain_ratio": yaw_gain_closed_form(pcfg, c),
            "cross_gain": cross_gain_closed_form(pcfg, c),
        }
    return WellPosedness(out, findings)
