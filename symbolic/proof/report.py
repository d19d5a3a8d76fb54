"""The Markdown report and the console summary of a :class:`~.runner.ProofRun`."""

from __future__ import annotations

import json
import platform
from typing import Any

import sympy as sp

from symbolic.config import VARIANTS

from .assumptions import ASSUMPTIONS, CONFIGURATIONS, LYAPUNOV_STEPS, Configuration
from .coords import LATEX_NAMES, Coords
from .runner import ProofRun

__all__ = ["tilde_form", "latex", "markdown", "summary"]

_r = lambda n: sp.Symbol(n, real=True)  # noqa: E731
FT = tuple(_r(f"Ft{i}") for i in (1, 2, 3))
_NAMES = {**LATEX_NAMES, **{ft: rf"\tilde F_{i}" for i, ft in enumerate(FT, 1)}}


def tilde_form(expr: Any, c: Coords | None = None) -> Any:
    """The residual with F_i - F_i_hat written as one symbol Ft_i, collected in them (for reading)."""
    c = c or Coords()
    hats = (_r("F1_hat"), _r("F2_hat"), _r("F3_hat"))
    e = sp.expand(sp.sympify(expr).xreplace({F: ft + h for F, ft, h in zip(c.F, FT, hats)}))
    if e == 0:
        return e
    return sp.collect(e, list(FT) + list(c.F_dot), func=sp.factor)


def latex(expr: Any) -> str:
    return sp.latex(tilde_form(expr), symbol_names=_NAMES)


def plain(expr: Any) -> str:
    return str(tilde_form(expr))


def _steps_off(run: ProofRun, conf: Configuration) -> list[str]:
    return [c.eq for c in run.chains[conf].checks if not c.holds]


def _smt(run: ProofRun, prefix: str) -> Any:
    return next((r for r in run.smt if r.claim.startswith(prefix)), None)


def _verdict(run: ProofRun) -> list[str]:
    """The findings, each sentence read off a computed result."""
    ch = run.chains
    out = []
    paper = Configuration("paper", True, True)
    off = _steps_off(run, paper)
    out.append(
        "- Under the paper's assumptions (lumped terms constant, true F2 in Q2_dot) the `paper` law's printed steps "
        + ("(12)-(44) all hold as exact identities." if not off else f"do NOT all hold: {', '.join(off)} fail.")
    )
    ce = Configuration("paper", True, False)
    out.append(
        "- T2 (41) with the true Q2_dot needs the unknown F2"
        + (
            " (checked: W1)"
            if run.wellposed
            and any(c.eq == "W1" and "needs the unknown F2" in c.title and c.holds for c in run.wellposed.checks)
            else ""
        )
        + ". With the certainty-equivalent Q2_dot (what any implementation, ours included, computes) the `paper` "
        f"law's steps {', '.join(_steps_off(run, ce)) or 'none'} fail; V6_dot - RHS(44) = "
        f"{plain(ch[ce].residuals['(44)'])}, which has no sign."
    )
    corr = Configuration("corrected", True, False)
    res = ch[corr].residuals
    out.append(
        "- With the `corrected` F2 law (F2_hat_dot = alpha_ve + vp cos(psi_e) S2) and the certainty-equivalent "
        f"Q2_dot, (44) {'holds exactly' if res['(44)'] == 0 else 'does NOT hold: ' + plain(res['(44)'])}"
        + (
            f"; the intermediate steps {', '.join(_steps_off(run, corr))} differ from print by "
            f"{plain(res[_steps_off(run, corr)[0]])} (the printed (31) is replaced), cancelled at (42)."
            if _steps_off(run, corr)
            else "."
        )
    )
    free = Configuration("corrected", False, False)
    out.append(
        "- Dropping F_i_dot = 0 leaves sum (F_i - F_i_hat) F_i_dot/gamma_i in every variant (for `corrected`: "
        f"V6_dot - RHS(44) = {plain(ch[free].residuals['(44)'])})."
    )
    if run.wellposed:
        w5 = [c for c in run.wellposed.checks if c.eq == "W5" and c.holds]
        if w5:
            out.append(
                "  The lumped terms are not constant along solutions: " + "; ".join(c.title for c in w5[:2]) + "."
            )
    moving = [x for x in run.counterexamples if "F moving" in x.config and x.verified]
    held = [x for x in run.counterexamples if "F moving" not in x.config and x.verified]
    if held or moving:
        out.append(
            f"- Concrete states with V6_dot > 0, verified on the numeric closed loop: {len(held)} where only the "
            f"Q2_dot assumption/F2 law mismatch acts, {len(moving)} with constant disturbances and the lumped "
            "terms moving (see Counterexamples)."
        )
    nonpos, zero, expo = _smt(run, "(44) RHS <="), _smt(run, "(44) RHS = 0"), _smt(run, "Theorem 1's")
    if nonpos and zero:
        out.append(
            f"- RHS(44) <= 0 for all positive gains and masses: {nonpos.status}; RHS(44) = 0 only at the origin of "
            f"the tracking errors (xe, ye, ue, alpha_ve, re, S1, S2): {zero.status} (z3)."
        )
    if expo and expo.status == "counterexample":
        shown = ", ".join(
            f"{k} = {v:g}" for k, v in expo.model.items() if k in ("F1", "F1_hat", "F2", "F2_hat", "F3", "F3_hat") and v
        )
        out.append(
            "- RHS(44) does not contain F_i - F_i_hat, so V6_dot is only negative *semi*-definite in Theorem 1's state "
            "rho: the proof's step V6_dot <= -2 gamma V6 fails for every gamma > 0 at once (z3 model with all "
            f"tracking errors 0 and {shown or 'some F_i != F_i_hat'}). Convergence of the estimation errors, and the "
            "exponential rate, do not follow from (44)."
        )
    if run.wellposed:
        w2 = {(c.config, c.title.split()[0]): c for c in run.wellposed.checks if c.eq == "W2"}
        free_ = sorted({k[1] for k, c in w2.items() if c.holds})
        dep = sorted({k[1] for k, c in w2.items() if not c.holds})
        out.append(
            f"- Input-free as the paper assumes: {', '.join(free_) or 'none'}; NOT input-free: "
            f"{', '.join(dep) or 'none'} (it contains -m33 rd_dot; rd depends on r through Q1, and on u)."
        )
        for v in VARIANTS:
            f = run.wellposed.findings.get(v)
            if f:
                out.append(
                    f"  Real tau_r coefficient of re_dot times m33 [{v}]: {f['yaw_gain_ratio']}; "
                    f"tau_u coefficient: {f['cross_gain']}."
                )
        pos = [r for r in run.smt if r.claim.startswith("yaw gain ratio > 0")]
        if pos:
            out.append(
                "  It vanishes where k2 xe = (1 [+gamma2/m22 corrected]) E vp cos(psi_e) and changes sign there; "
                "positive wherever vp |cos psi_e| (1 [+gamma2/m22]) >= k2: "
                + ", ".join(f"{r.claim.split('[')[-1].rstrip(']')} {r.status}" for r in pos)
                + "."
            )
        for g in run.gain_points[:1]:
            out.append(
                f"  On the paper's circle (vp = {g['vp']:g} m/s, k2 = {run.cfg.gains.k2:g}) it vanishes e.g. at "
                f"psi_e = {g['psi_e']} rad, ye = 0, xe = {g['xe']:.3f} m (CasADi: {g['ratio at the point']:.1e}; "
                f"{g['ratio at xe + 0.05 m']:.2e} at xe + 5 cm)."
            )
        w4 = [c for c in run.wellposed.checks if c.eq == "W4" and not c.holds]
        for c in w4:
            out.append(f"- law_quantities' `yaw_gain` (status bit) [{c.config}]: " + "; ".join(c.notes))
    out += _adaptation_verdict(run)
    out += _forward_verdict(run)
    return out


def _forward_verdict(run: ProofRun) -> list[str]:
    f = run.forward
    if f is None:
        return []
    bad = [c.title for c in f.checks if not c.holds] + [r.claim for r in f.smt if not r.proved]
    return [
        "- **Forward supervisor (`[options] forward = true`).** "
        + (
            "Proven on its expressions: a switch never moves tau or an estimate (at dt = 0 every continuous state "
            "is itself, whatever the mode); the handover region and track's exit region are disjoint, and no switch "
            f"back happens within a period in which |psi_e| moves less than {f.margins['psi_off - psi_on [rad]']:g} "
            f"rad and e less than {f.margins['e_off - e_on [m]']:g} m; the approach's heading function 1 - cos(chi) "
            "decreases at -turn_rate sin(chi) sigma(chi) <= 0, zero only at chi = 0; on a straight reference its "
            "cross- and along-track errors decrease; the reversed motion psi_e = pi is no equilibrium of the "
            "supervised loop (track leaves it, approach turns away from it). Measured only: the inner loops, "
            "forward-safety of the handover region, convergence and switch counts of the switched loop "
            "(docs/forward.md)."
            if not bad
            else "FAILS: " + "; ".join(bad)
        )
    ]


def _adaptation_verdict(run: ProofRun) -> list[str]:
    a = run.adaptation
    if a is None:
        return []
    out = []
    gam = [c for c in a.checks if c.eq == "gamma"]
    out.append(
        "- **Adaptation gains.** With F_i_hat_dot = gamma_i (the paper's rate) and (F_i - F_i_hat)^2/(2 gamma_i) in "
        "V2, V4, V5, the chain (12)-(44) "
        + (
            "holds with gamma1, gamma2, gamma3 positive symbols, i.e. for every gamma_i > 0, and reduces exactly to "
            "the paper's V6 (39) and laws (23), (31), (43) at gamma_i = 1"
            if all(c.holds for c in gam)
            else "does NOT carry over: " + "; ".join(c.title for c in gam if not c.holds)
        )
        + ". RHS(44) does not contain gamma_i: the gains change how fast the estimates move, not the bound on V6_dot."
    )
    ident = [c for c in a.checks if c.eq == "proj" and c.must_hold]
    signs = [r for r in a.smt if r.must_prove and r.claim.startswith("projection")]
    clamps = [r for r in a.smt if r.claim.startswith("Euler clamp")]
    dropped = [r for r in a.smt if "dropped" in r.claim]
    raw_T = next((c for c in a.checks if c.eq == "proj" and not c.must_hold), None)
    out.append(
        "- **Projection.** V6_dot with the projected rates = V6_dot without - sum "
        "(F_i - F_i_hat)(proj_i - raw_i)/gamma_i: "
        + ("exact identity" if ident and all(c.holds for c in ident) else "**identity FAILS**")
        + f" ({', '.join(c.config.split(' |')[0] for c in ident)} builds). Each added term is <= 0 whenever "
        "|F_i| <= F_i_max (assumption `estimate_bounds`): "
        + ", ".join(f"{r.claim.split(':')[0].removeprefix('projection of ')} {r.status}" for r in signs)
        + " (z3, on `symbolic.guards.project_rate` itself, all bounds and gains). So V6_dot <= RHS(44) wherever the "
        "unprojected identity holds. Dropping the assumption, z3 finds states where the projection raises V6_dot ("
        + ", ".join(r.status for r in dropped)
        + "). The Euler step's clamp never moves an estimate away from a true "
        "value inside its interval: "
        + ", ".join(r.status for r in clamps)
        + "."
        + (
            f" T1 (21) and T2 (41) hold the applied (projected) rate; with the raw one V6_dot would gain "
            f"{plain(raw_T.residual)}, which has no sign."
            if raw_T is not None and not raw_T.holds
            else ""
        )
    )
    rv = a.reversed
    if rv is not None:
        ok = all(c.holds for c in rv.checks)
        out.append(
            "- **What V6 cannot see.** "
            + (
                "Every error coordinate (xe, ye, ue, alpha_ve, re, S1, S2) and every F_i - F_i_hat vanish, and so does "
                "V6, on the reversed motion psi_e = pi: x = xd, y = yd, psi = psi_d + pi, u = -vp, v = 0, "
                "r = psi_d_dot + F2_hat/(m22 vp), tau_u = -F1_hat, tau_r = -F3_hat (exact, on law_quantities); all "
                "rates of the error dynamics vanish there too: it is an equilibrium, like the forward one (psi_e = 0, "
                "u = vp, r = psi_d_dot - F2_hat/(m22 vp)). V6 depends on psi_e only through cos(psi_e) in Q2, which "
                "multiplies alpha_ve = 0. Theorem 1's conclusion (the errors tend to 0) therefore holds for the "
                "reversed motion as well and cannot exclude it: the runs that settle into reverse tracking converge "
                "in exactly the sense the theorem promises."
                if ok
                else "the reversed-motion computation FAILS: " + "; ".join(c.title for c in rv.checks if not c.holds)
            )
        )
    return out


def summary(run: ProofRun, seconds: float | None = None) -> str:
    lines = ["symbolic.prove: the Lyapunov argument of Xu, Wang & Qiao (2015), Theorem 1, on symbolic.law"]
    rates = run.rates.checks
    lines.append(f"error dynamics (4)-(41): {sum(c.holds for c in rates)}/{len(rates)} hold")
    lines.append(
        f"anchors (proof quantities == law_quantities): {sum(c.holds for c in run.anchors)}/{len(run.anchors)}"
    )
    lines.append("Lyapunov chain, V6_dot - RHS per step:")
    for conf in CONFIGURATIONS:
        ch = run.chains[conf]
        bad = [c.eq for c in ch.checks if not c.holds]
        tag = "" if conf.must_hold is None else "  [must hold]"
        if not bad:
            lines.append(f"  {conf.short:38s} all of (12)-(44) hold as printed{tag}")
        else:
            r44 = ch.residuals["(44)"]
            lines.append(
                f"  {conf.short:38s} off from print: {','.join(bad)}; (44) "
                + ("holds" if r44 == 0 else f"residual = {plain(r44)}")
                + tag
            )
    if run.adaptation:
        for eq, what in (
            ("gamma", "adaptation gains (gamma_i symbols, = paper at 1)"),
            ("proj", "projection identity"),
            ("V6=0", "reversed equilibrium psi_e = pi in the zero set of V6"),
        ):
            chk = [c for c in run.adaptation.checks if c.eq == eq and c.must_hold]
            lines.append(f"{what}: {sum(c.holds for c in chk)}/{len(chk)} hold")
    if run.delay:
        d1 = [c for c in run.delay.checks if c.eq == "D1"]
        lines.append(
            "measurement delay: V6_dot's coefficients in the controller-state rates "
            f"{sum(c.holds for c in d1)}/{len(d1)} hold; predictor order 4 "
            f"(Taylor h^0..h^4) {'holds' if run.delay.order_holds else 'FAILS'}"
        )
    if run.forward:
        fc = run.forward.checks
        lines.append(f"forward supervisor (options.forward): {sum(c.holds for c in fc)}/{len(fc)} hold")
    if run.wellposed:
        for c in run.wellposed.checks:
            if c.eq in ("W2", "W4") and not c.holds:
                lines.append(
                    f"  well-posedness {c.eq} [{c.config}]: NOT {c.title}" + (f" ({c.notes[0]})" if c.notes else "")
                )
    for r in run.smt:
        lines.append(f"SMT: {r.claim}: {r.status} ({r.seconds:.2f} s)")
    for x in run.cross:
        lines.append(
            f"numeric {x.label}: {'pass' if x.passed else 'FAIL'} on {x.n} states "
            f"(worst AD {max(v for k, v in x.worst.items() if k.startswith('AD')):.1e}, "
            f"FD {max(v for k, v in x.worst.items() if k.startswith('FD')):.1e}; "
            f"printed (44) alone off by {x.printed_gap:.1e})" + "".join(f"; {n}" for n in x.notes)
        )
    for x in run.rhs_anchor:
        lines.append(
            f"CasADi anchor {x.variant}: {x.function} == proof law on {x.n_compared}/{x.n} states "
            f"(worst {x.worst:.1e}) {'pass' if x.passed else 'FAIL'}"
        )
    for x in run.counterexamples:
        v = next((val for k, val in x.values.items() if k.startswith("V6_dot (AD")), float("nan"))
        lines.append(
            f"counterexample [{x.config}]: V6_dot = {v:.4g} > 0 {'(verified)' if x.verified else '(NOT verified)'}"
        )
    fails = run.failures()
    lines.append(
        "result: "
        + (
            "every statement that should hold holds"
            if not fails
            else f"FAIL, first failing lemma {run.failing_lemmas()[0] if run.failing_lemmas() else '-'}: "
            + "; ".join(fails[:5])
        )
    )
    if seconds is not None:
        lines.append(f"time: {seconds:.1f} s")
    return "\n".join(lines)


def _adaptation_section(run: ProofRun) -> list[str]:
    a = run.adaptation
    if a is None:
        return []
    md = ["## Adaptation gains and projection of the estimates\n"]
    md.append(
        "What they are, for a user: `[gains] gamma1, gamma2, gamma3` (> 0, default 1 = the paper) scale the adaptive "
        "laws, F1_hat_dot = gamma1 (ue + c1 S1), F2_hat_dot = gamma2 alpha_ve (+ vp cos(psi_e) S2 `corrected`), "
        "F3_hat_dot = gamma3 (re + c2 S2): a larger gamma_i lets F_i_hat follow the lumped term F_i faster (more "
        "noise passes into it, too). `[options] projection = true` (default; needs `guards`) keeps each estimate in "
        "[-F_i_hat_max, F_i_hat_max] (defaults 2000 N, 1000 N, 1000 N m; the paper's runs peak at 236 N, 7.5 N, "
        "49 N m): the rate is set to 0 where the estimate is at a bound and points outward (the discontinuous "
        "projection of Ioannou & Sun, sec. 8.5.3, chosen over the smooth one because it leaves the law bit-identical "
        "wherever no bound is reached, and needs no second, inner boundary), and the Euler step clamps the "
        "estimate into its interval. Together with the actuator clamp, the controller state stays in the box the "
        "API headers state (`*_F1_HAT_MAX`, ...; hypothesis test on the compiled C).\n"
    )
    md.append("| id | statement | configuration | status | residual |")
    md.append("|---|---|---|---|---|")
    for ch in a.checks:
        if ch.eq in ("gamma", "proj"):
            res = "" if ch.holds else f"${latex(ch.residual)}$"
            md.append(
                f"| {ch.eq} | {ch.title} | {ch.config.split(' |')[0]} | {_status(ch.holds, ch.must_hold)} | {res} |"
            )
    md.append("")
    md.append("| claim (z3) | result | model |")
    md.append("|---|---|---|")
    for r in a.smt:
        model = ", ".join(f"{k}={v:.4g}" for k, v in r.model.items())
        md.append(f"| {r.claim} | {r.status} | {model} |")
    md.append("")
    rv = a.reversed
    if rv is not None:
        md.append("## Zero set of V6: the reversed equilibrium\n")
        md.append(
            "Raw state (reference free, estimates free; psi_d = atan2(yd_dot, xd_dot), vp = |(xd_dot, yd_dot)|):\n"
        )
        md.append("| signal | value |")
        md.append("|---|---|")
        for k, v in rv.state.items():
            md.append(f"| {k} | `{v}` |")
        md.append("")
        md.append("| check | configuration | status |")
        md.append("|---|---|---|")
        for ch in rv.checks:
            md.append(f"| {ch.title} | {ch.config.split(' |')[0]} | {_status(ch.holds, ch.must_hold)} |")
        md.append("")
        md.append(
            f"The law's rhs Function (`{rv.function}`, guards on) at this state on the circle at t = 0 "
            "(F_hat = 40 N, 5 N, -3 N m): "
            + ", ".join(f"{k} = {v:.2g}" for k, v in rv.numeric.items())
            + " (T1, T2 = -ks sgn(S) of a rounding residual of S; sgn(0) = 0 in the proof and in C).\n"
        )
    return md


def _delay_section(run: ProofRun) -> list[str]:
    d = run.delay
    if d is None:
        return []
    md = ["## Measurement delay and prediction error (issue 23)\n"]
    md.append(
        "Setting: the plant is at X = (eta, nu), the law reads X_hat = X + delta (the predictor's error, "
        "`symbolic.predictor`; without compensation delta = X(t - tau) - X(t)); the controller state c = "
        "(tau_u, tau_r, F1_hat, F2_hat, F3_hat) and the reference are the same. V6 is a function of the true "
        "state and c, so only c_dot = f(X_hat) changes, and V6_dot = (V6_dot with the law at X) + "
        "sum_j g_j (f_j(X_hat) - f_j(X)), g_j the coefficient of c_j's rate:\n"
    )
    md.append("| id | statement | status | residual |")
    md.append("|---|---|---|---|")
    for ch in d.checks:
        res = "" if ch.holds else f"${latex(ch.residual)}$"
        md.append(f"| {ch.eq} | {ch.title} | {_status(ch.holds, ch.must_hold)} | {res} |")
    md.append("")
    md.append(
        "So, with F3 expanded (its rd_dot holds F2_hat_dot): **the extra term is** S1 Delta T1 + S2 Delta T2 + "
        "(S1 - F~1/gamma1) Delta F1_hat_dot + (m33 (re + c2 S2)/(m22 vp cos psi_e) - F~2/gamma2) Delta F2_hat_dot + "
        "(S2 - F~3/gamma3) Delta F3_hat_dot (F~i = Fi - Fi_hat, Delta f = f(X_hat) - f(X)): linear in the errors and "
        "the estimation errors, computed above."
    )
    if d.order is not None:
        o = d.order
        md.append(
            f"\n**Exactness (D2, computed in double precision).** On {o.n} random states and inputs, the Taylor "
            "coefficients in the period h of the predictor's one-period map (Taylor-mode arithmetic over "
            "`predict_state` itself) and of the exact flow of model (1) (Picard iteration) agree through h^4 "
            f"(largest relative difference {max(o.rel_diff[:5]):.1e}, rounding) and differ at h^5 "
            f"({o.rel_diff[5]:.2f}): for the nominal undisturbed model the prediction is exact up to a local "
            f"error O(h^5) per stored period (position: median |coefficient| {o.local_constant:.3g} m/s^5), "
            "i.e. delta = the integration error. N periods compose N such maps (global O(h^4)); where a velocity "
            "changes sign inside a period, |u| is not smooth and the order there is lower."
        )
    if d.lipschitz is not None:
        L = d.lipschitz
        md.append(
            f"\n**Size (D3, measured).** The law's Lipschitz constants in the measured state, |df/dX| (2-norm over "
            f"x, y, psi, u, v, r in SI units), on {L.n} sampled states of the non-singular domain "
            "(`symbolic.sampling`), configured gains:\n"
        )
        md.append("| quantity | median | 95th percentile | max |")
        md.append("|---|---|---|---|")
        for k, (a, b, cmax) in L.rows.items():
            md.append(f"| {k} | {a:.4g} | {b:.4g} | {cmax:.4g} |")
        md.append("")
        md.append(
            "The sgn terms of T1, T2 jump only where S_i changes sign between X and X_hat, i.e. where "
            "|S_i(X)| <= L_Si |delta|, and there S_i ks_i (sgn S_i(X_hat) - sgn S_i(X)) <= 2 ks_i L_Si |delta|. "
            "Hence |extra term| <= K |delta|, K = sum_j |g_j| L_j + 2 ks1 L_S1 + 2 ks2 L_S2, and V6_dot <= "
            "RHS(44) + (the configuration's residual) + K |delta|. **What is proven and what is not:** D1 is exact; "
            "D2 is a computation in double precision of the scheme's order; the bound by K and the sgn argument "
            "are derived by hand from D1, not machine-checked; L_j are measured on samples, not bounded over a "
            "region. Consequence (hand-derived): RHS(44) is negative definite in rho = (xe, ye, ue, alpha_ve, re, "
            "S1, S2) (z3 above) but not in the estimation errors F~, which enter K through g; with F~ bounded (the "
            "projection keeps |F_i_hat| <= F_i_max, proved above, and |F_i| <= F_i_max is assumed) K|delta| is "
            "at most linear in rho, so rho is ultimately bounded in a set that shrinks with |delta|. Uncompensated, "
            "|delta| ~ tau vp in the position even at zero tracking error (the reference moves), so the bound does "
            "not vanish: the latency floor vp delay dt (measured 0.2000 m at vp 1 m/s, dt 0.1 s, delay 2). "
            "Compensated on the nominal model, delta is the integration error of D2 (tests/delay: 1.4e-6 m at "
            "N = 10, dt 0.1 s); on a mismatched plant it adds the model's error over the horizon (docs/delay.md).\n"
        )
    return md


def _forward_section(run: ProofRun) -> list[str]:
    f = run.forward
    if f is None:
        return []
    fp = run.cfg.with_options(forward=True).forward
    md = ["## Forward supervisor (options.forward)\n"]
    md.append(
        "`symbolic/forward.py` and `symbolic.law.controller_step`, with the configuration's `[forward]` parameters "
        f"(psi_on = {fp.psi_on:g} rad, psi_off = {fp.psi_off:g} rad, e_on = {fp.e_on:g} m, e_off = {fp.e_off:g} m, "
        f"lookahead = {fp.lookahead:g} m, turn_rate = {fp.turn_rate:g} rad/s, speed_margin = {fp.speed_margin:g}, "
        f"speed_scale = {fp.speed_scale:g} m). Proven below: no jump of tau or of any estimate at a switch, the "
        "hysteresis, the approach law's own Lyapunov functions under ideal inner loops (r = r_a, u and v constant), "
        "and that the reversed motion leaves the zero set of the supervised loop. **Only measured** "
        "(docs/forward.md, on the campaign's draws): that the inner loops reach u_a, r_a under model error, "
        "disturbances, noise, delay and lag; that the paper's law keeps the vehicle forward once handed over inside "
        "the region; convergence of the switched closed loop; the number of switches.\n"
    )
    md.append("| id | statement | configuration | method | status |")
    md.append("|---|---|---|---|---|")
    for ch in f.checks:
        md.append(f"| {ch.eq} | {ch.title} | {ch.config} | {ch.method} | {_status(ch.holds, ch.must_hold)} |")
    md.append("")
    md.append("| claim (z3) | result | time [s] |")
    md.append("|---|---|---|")
    for r in f.smt:
        md.append(f"| {r.claim} | {r.status} | {r.seconds:.2f} |")
    md.append("")
    for a in sorted({a for r in f.smt for a in r.axioms}):
        md.append(f"- Assumed in SMT, not proved by z3: {a}.")
    md.append("")
    md.append(
        "One-period bounds under which no switch is undone in the next period (psi_e and e as measured, so "
        "the change of the measurement noise between two samples counts too): "
        + "; ".join(f"{k} = {v:g}" for k, v in f.margins.items())
        + ".\n"
    )
    md.append(
        "The emitted step (CasADi, guards on) at the reversed motion on the circle at t = 0, stored mode track: "
        + ", ".join(f"{k} = {v:g}" for k, v in f.numeric.items())
        + ".\n"
    )
    return md


def _status(ok: bool, must: bool) -> str:
    if ok:
        return "holds"
    return "**FAILS**" if must else "residual"


def markdown(run: ProofRun, seconds: float | None = None) -> str:
    md: list[str] = []
    md.append("# Proof check of Theorem 1 (Xu, Wang & Qiao, Ocean Eng. 105, 2015)\n")
    md.append(
        "Generated by `python -m symbolic.prove`. Every statement below was computed from the law as "
        "`symbolic.law.law_quantities` writes it (the expressions `codegen` emits), guards off, with every gain "
        "and mass a positive symbol; nothing of the law is retyped in the proof.\n"
    )
    fails = run.failures()
    md.append(
        f"**Result:** {'every statement that should hold holds (exit 0)' if not fails else 'FAILURES (exit 1): ' + '; '.join(fails)}\n"  # noqa: E501
    )
    md.append("## Verdict\n")
    md += _verdict(run)
    md.append("")
    md.append("## Method\n")
    md.append(
        "1. **Raw closed loop.** Signals as SymPy symbols; their rates are model (1) (`symbolic.model`) with "
        "disturbances tau_w, the reference moving with its derivatives (third: xd_dddot, yd_dddot), the controller "
        "state with generic rates T1, T2, F_i_hat_dot. `sign` is an undefined function sgn; the only property used "
        "is S sgn(S) = |S|.\n"
        "2. **Error dynamics** (4)-(38): each printed equation over the error coordinates is mapped to the law's raw "
        "expressions and compared with the true derivative along the closed loop; the difference is put over a "
        "common denominator and its numerator expanded and reduced with sin^2 + cos^2 = 1 to 0.\n"
        "3. **Lyapunov chain** (12)-(44): V1..V6 (the paper's) are differentiated by the chain rule over the "
        "coordinates, whose rates are the proved error dynamics; the law's T1, T2 and adaptive laws, built from "
        "`symbolic.law`'s functions over the coordinates, are substituted step by step as in the paper. Each printed "
        "right-hand side is subtracted; the residual is reduced exactly.\n"
        "4. **Anchors:** each quantity the chain builds over the coordinates, mapped back to the raw signals, is "
        "identical to `law_quantities`' own, for each law build.\n"
        "5. **SMT** (z3) on the chain's own expressions (square roots and |S| as constrained auxiliaries).\n"
        "6. **Numeric:** the closed loop rebuilt in CasADi from `law_quantities` and `symbolic.model`; V6_dot by AD "
        "(`jtimes`) and by central finite differences along the vector field, against the symbolic result.\n"
    )
    md.append("## Assumptions\n")
    md.append("| name | statement | droppable | where |")
    md.append("|---|---|---|---|")
    for a in ASSUMPTIONS:
        md.append(f"| `{a.name}` | {a.statement} | {'yes: residual derived' if a.droppable else 'no'} | {a.source} |")
    md.append("")
    md.append("## Error dynamics (raw closed loop)\n")
    md.append("| eq. | statement | status | method | time [s] |")
    md.append("|---|---|---|---|---|")
    for ch in run.rates.checks:
        md.append(f"| {ch.eq} | {ch.title} | {_status(ch.holds, ch.must_hold)} | {ch.method} | {ch.seconds:.2f} |")
    md.append("")
    n_ok = sum(a.holds for a in run.anchors)
    md.append(
        f"**Anchors:** {n_ok}/{len(run.anchors)} re-composed quantities identical to `law_quantities`' "
        "(E, S1, S2, Q2, F_i_hat_dot, T1, T2 per law build; shared coordinates across builds)."
    )
    bad = [a for a in run.anchors if not a.holds]
    for a in bad:
        md.append(f"- **FAILS:** {a.title}")
    md.append("")
    md.append("## Lyapunov chain (12)-(44) per configuration\n")
    md.append("Cells: `holds`, or the residual V_k_dot - RHS(k) (F~_i = F_i - F_i_hat). **Bold** = must hold.\n")
    head = "| step | " + " | ".join(conf.short for conf in CONFIGURATIONS) + " |"
    md.append(head)
    md.append("|---" * (len(CONFIGURATIONS) + 1) + "|")
    for step in LYAPUNOV_STEPS:
        row = [step]
        for conf in CONFIGURATIONS:
            chk = next(x for x in run.chains[conf].checks if x.eq == step)
            cell = "holds" if chk.holds else f"${latex(chk.residual)}$"
            if chk.must_hold:
                cell = f"**{cell}**" if chk.holds else f"**FAILS: {cell}**"
            row.append(cell)
        md.append("| " + " | ".join(row) + " |")
    md.append("")
    md.append("### Residual of (44), V6_dot - RHS(44), per variant and assumption\n")
    for conf in CONFIGURATIONS:
        res = run.chains[conf].residuals["(44)"]
        md.append(f"- {conf.name}:\n\n  $$V_6' - \\mathrm{{RHS}}(44) = {latex(res)}$$\n")
    md.append("RHS(44) as printed (and as checked):\n")
    md.append(f"$$ {sp.latex(run.chains[CONFIGURATIONS[0]].rhs44, symbol_names=_NAMES)} $$\n")
    if run.wellposed:
        md.append("## Well-posedness and implementability\n")
        md.append("| id | variant | statement | status | note |")
        md.append("|---|---|---|---|---|")
        for ch in run.wellposed.checks:
            note = "; ".join(ch.notes) if ch.notes else ("" if ch.holds else str(ch.residual))
            status = "holds" if ch.holds else ("**FAILS**" if ch.must_hold else "does not hold (finding)")
            md.append(f"| {ch.eq} | {ch.config} | {ch.title} | {status} | {note} |")
        md.append("")
        for v in VARIANTS:
            f = run.wellposed.findings.get(v)
            if f:
                md.append(
                    f"**Effective input gains ({v}).** Real coefficient of tau_r in re_dot, times m33 "
                    "(1 in (33) as printed):\n"
                )
                md.append(
                    f"$$ m_{{33}}\\,\\frac{{\\partial \\dot r_e}}{{\\partial \\tau_r}} = "
                    f"{sp.latex(f['yaw_gain_ratio'], symbol_names=_NAMES)} $$\n"
                )
                md.append(
                    f"$$ \\frac{{\\partial \\dot r_e}}{{\\partial \\tau_u}} = "
                    f"{sp.latex(f['cross_gain'], symbol_names=_NAMES)} $$\n"
                )
        md.append(
            "The yaw gain vanishes on the surface k2 xe = (1 [+gamma2/m22]) E vp cos(psi_e) and changes sign across it "
            "(below: the gain at the point and 5 cm further in xe). Since |xe| < E, it is positive wherever "
            "vp |cos psi_e| (1 [+gamma2/m22]) >= k2 (z3, below); where vp |cos psi_e| (1 [+gamma2/m22]) < k2, xe/E = "
            "(1 [+gamma2/m22]) vp cos(psi_e)/k2 lies in (-1, 1) and has solutions, such as the points below. "
            "`symbolic.wellposed.yaw_input_gain_ratio(m, cfg, signals)` builds it over any backend (CasADi for a "
            "status bit).\n"
        )
        md.append("| variant | psi_e [rad] | xe [m] | ye | vp [m/s] | gain ratio at point (CasADi) | at xe + 0.05 m |")
        md.append("|---|---|---|---|---|---|---|")
        for g in run.gain_points:
            md.append(
                f"| {g['variant']} | {g['psi_e']} | {g['xe']:.4f} | 0 | 1 | {g['ratio at the point']:.2e} | "
                f"{g['ratio at xe + 0.05 m']:.3e} |"
            )
        md.append("")
        if run.gain_points:
            g = run.gain_points[0]
            md.append(
                "Raw state of the first row (circle at t = 0): "
                f"`{json.dumps({k: [round(v, 6) for v in x] for k, x in g['state'].items()})}`\n"
            )
        div = run.wellposed.findings.get("divisors", {})
        if div:
            md.append(
                "Divisors of the emitted law: " + "; ".join(f"{v}: {', '.join(d)}" for v, d in div.items()) + ".\n"
            )
    md += _adaptation_section(run)
    md += _delay_section(run)
    md += _forward_section(run)
    md.append("## Sign of (44) (z3)\n")
    md.append("| claim | result | time [s] | model |")
    md.append("|---|---|---|---|")
    shown = {id(r) for r in run.adaptation.smt} if run.adaptation else set()
    own = {id(r) for r in run.forward.smt} if run.forward else set()
    for r in (r for r in run.smt if id(r) not in shown | own):
        model = (
            ""
            if not r.model
            else ", ".join(f"{k}={v:.4g}" for k, v in r.model.items() if not k.startswith(("sqrt_", "abs_")))
        )
        md.append(f"| {r.claim} | {r.status}{' (' + r.reason + ')' if r.reason else ''} | {r.seconds:.2f} | {model} |")
    md.append("")
    axioms = sorted({a for r in run.smt if id(r) not in own for a in r.axioms})
    for a in axioms:
        md.append(f"- Assumed in SMT, not proved by z3: {a}.")
    md.append("")
    md.append("## Counterexamples (assumption dropped: a concrete state with V6_dot > 0)\n")
    for x in run.counterexamples:
        md.append(f"### {x.config}\n")
        md.append(f"{x.how}; {'verified on the numeric closed loop' if x.verified else '**not verified**'}.\n")
        if x.smt is not None and x.smt.model:
            md.append("SMT model: " + ", ".join(f"{k} = {v:.6g}" for k, v in x.smt.model.items()) + "\n")
        md.append(
            "Raw state (eta = x, y, psi; nu = u, v, r; ctrl = tau_u, tau_r, F1_hat, F2_hat, F3_hat; "
            "ref = xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot; ref3; tau_w):\n"
        )
        md.append(
            "```json\n"
            + json.dumps({k: [round(float(v), 10) for v in vals] for k, vals in x.state.items()}, indent=None)
            + "\n```\n"
        )
        md.append("| quantity | value |")
        md.append("|---|---|")
        for k, v in x.values.items():
            md.append(f"| {k} | {v:.6g} |")
        md.append("")
    md.append("## Numeric cross-check\n")
    if run.cross:
        x0 = run.cross[0]
        md.append(
            f"{x0.n} random states per law build (symbolic.sampling, |cos psi_e| >= 0.2, plus random reference "
            f"third/fourth derivatives and disturbances with rates); error relative to the size of the summed "
            f"terms. Tolerances: AD {x0.rtol_ad:g} (rounding only), FD {x0.rtol_fd:g} (step "
            f"{__import__('symbolic.proof.numeric', fromlist=['FD_STEP']).FD_STEP:g} s). Engine: {x0.engine}.\n"
        )
        md.append("| law | " + " | ".join(x0.worst) + " | pass | printed (44) alone, worst |")
        md.append("|---" * (len(x0.worst) + 3) + "|")
        for x in run.cross:
            md.append(
                f"| {x.label} | "
                + " | ".join(f"{v:.1e}" for v in x.worst.values())
                + f" | {'yes' if x.passed else '**no**'} | {x.printed_gap:.1e} |"
            )
        md.append("")
    if run.rhs_anchor:
        md.append(
            "**CasADi anchor:** the proof's SymPy law, gains at the configured values, against "
            f"`{run.rhs_anchor[0].function}(cfg)` (guards as configured) on random states where no guard "
            "acts (codegen's own Function, `codegen.functions.rhs_function`, is anchored the same way by "
            "tests/codegen/test_anchor.py):\n"
        )
        for x in run.rhs_anchor:
            md.append(
                f"- {x.variant}: {x.n_compared}/{x.n} states compared, worst relative difference {x.worst:.1e} "
                f"(tolerance {x.rtol:g}): {'pass' if x.passed else '**FAIL**'}"
            )
        md.append("")
    md.append("## Where this derivation differs from the spec transcription\n")
    ce = run.chains[Configuration("paper", True, False)]
    gap = next((x for x in run.rates.checks if x.title.startswith("certainty equivalence")), None)
    md.append(
        "- The spec and the paper write T2 (41) with Q2_dot containing alpha_ve_dot of (28), i.e. the unknown F2; "
        "the law computes it by certainty equivalence (v_dot -> F2_hat/m22). "
        f"The gap is vp cos(psi_e) (F2 - F2_hat)/m33 ({'proved' if gap and gap.holds else 'NOT proved'}), "
        "and with the `paper` F2 law it is what makes "
        f"{', '.join(c_.eq for c_ in ce.checks if not c_.holds) or 'nothing'} differ from print."
    )
    if run.wellposed:
        f3 = [x for x in run.wellposed.checks if x.eq == "W2" and x.title.startswith("F3") and not x.holds]
        if f3:
            md.append(
                "- (33) holds only by defining F3 with the closed-loop rd_dot, which contains tau_r and tau_u (and "
                "its rate T2): F3 is not the input-free 'lumped uncertainty' the text describes."
            )
    off = [x.eq for x in run.rates.checks if not x.holds]
    md.append(
        "- The spec's error dynamics (4), (11), (13), (16), (18), (25), (28), (33), (36), (38) were derived here, "
        + ("and all agree with the transcription." if not off else f"and {', '.join(off)} do NOT agree.")
    )
    md.append(
        "- The spec's F1 needs only the reference's second derivative (through ud_dot); F3 needs the third "
        "(through rd_dot), which the controller never reads.\n"
    )
    md.append("## Timings\n")
    md.append("| part | seconds |")
    md.append("|---|---|")
    for k, v in run.timings.items():
        md.append(f"| {k} | {v:.2f} |")
    if seconds is not None:
        md.append(f"| **total (`python -m symbolic.prove`, in process)** | {seconds:.2f} |")
    md.append("")
    md.append(
        f"Python {platform.python_version()}, SymPy {sp.__version__}, "
        f"CasADi {__import__('casadi').__version__}, z3 {__import__('z3').get_version_string()}.\n"
    )
    return "\n".join(md)
