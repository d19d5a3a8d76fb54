"""The backstepping + adaptive dynamical sliding mode law, eqs. (7)-(43), written once.

Each quantity is a small function over a backend ``m`` (SymPy for the proof,
CasADi for the generated C, NumPy where no derivative is needed), named after
the paper's symbol. :func:`law_quantities` composes them for one set of
signals; every derivative in it (xe_dot, ye_dot, vp_dot, psi_d_dot, Q1,
Q2_dot) is the exact total derivative along the rates of
:func:`symbolic.signals.measured_rates`.

The single place where the law departs from exact differentiation is
:func:`certainty_equivalent_rates`: Q2_dot needs the sway acceleration, which
contains the unknown lumped term F2, and the controller uses its estimate.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from typing import Any, Callable, Sequence

from . import forward, guards, predictor, reference
from .backend import Backend
from .config import Config, Gains, Options
from .predictor import PredictionBox
from .signals import CTRL, Signals, extra_state, forward_state, measured_rates

__all__ = [
    "alpha_v",
    "E",
    "ud",
    "alpha_vd",
    "S1",
    "F1_hat_dot",
    "T1",
    "rd",
    "F2_hat_dot",
    "Q2",
    "S2",
    "F3_hat_dot",
    "T2",
    "switch",
    "certainty_equivalent_rates",
    "LawQuantities",
    "law_quantities",
    "ControllerStep",
    "controller_step",
]

#: An additive term of alpha_vd (9) as a function of (m, vp, sin_e, cos_e): docs/forward.md's candidate (b).
AlphaVdTerm = Callable[[Backend, Any, Any, Any], Any]


def switch(m: Backend, opts: Options, S: Any) -> Any:
    """The switching term of (21), (41): sgn(S), or sat(S/phi) / tanh(S/phi) as boundary layer."""
    if opts.switching == "sign":
        return m.sign(S)
    if opts.switching == "sat":
        return m.fmin(1, m.fmax(-1, S / opts.boundary_layer))
    return m.tanh(S / opts.boundary_layer)


def alpha_v(vp: Any, sin_e: Any) -> Any:
    """Virtual velocity alpha_v = vp sin(psi_e), eq. (7)."""
    return vp * sin_e


def E(m: Backend, xe: Any, ye: Any) -> Any:
    """E = sqrt(1 + xe^2 + ye^2), below eq. (9): keeps the virtual controls bounded."""
    return m.sqrt(1 + xe**2 + ye**2)


def ud(g: Gains, vp: Any, cos_e: Any, xe: Any, E_: Any) -> Any:
    """Desired surge velocity ud = vp cos(psi_e) - k1 xe/E, eq. (8)."""
    return vp * cos_e - g.k1 * xe / E_


def alpha_vd(g: Gains, v: Any, ye: Any, E_: Any) -> Any:
    """Desired virtual velocity alpha_vd = -v - k2 ye/E, eq. (9)."""
    return -v - g.k2 * ye / E_


def S1(g: Gains, m11: float, ue: Any, F1_hat: Any, tau_u: Any, xe: Any) -> Any:
    """Surge sliding surface S1 = c1 ue + (F1_hat + tau_u)/m11 + xe/m11, eq. (15)."""
    return g.c1 * ue + (F1_hat + tau_u) / m11 + xe / m11


def F1_hat_dot(g: Gains, ue: Any, S1_: Any) -> Any:
    """Adaptive law of F1, eq. (23), with adaptation gain gamma1 (1 in the paper)."""
    return g.gamma1 * (ue + g.c1 * S1_)


def T1(
    m: Backend,
    g: Gains,
    opts: Options,
    m11: float,
    F1_hat: Any,
    tau_u: Any,
    F1_hat_dot_: Any,
    xe_dot: Any,
    ue: Any,
    S1_: Any,
) -> Any:
    """tau_u_dot = -c1 (F1_hat + tau_u) - F1_hat_dot - xe_dot - m11 ue - ks1 sgn(S1) - ws1 S1, eq. (21)."""
    return -g.c1 * (F1_hat + tau_u) - F1_hat_dot_ - xe_dot - m11 * ue - g.ks1 * switch(m, opts, S1_) - g.ws1 * S1_


def rd(
    g: Gains,
    m22: float,
    psi_d_dot: Any,
    vp_dot: Any,
    sin_e: Any,
    den: Any,
    F2_hat: Any,
    Q1: Any,
    alpha_ve: Any,
    ye: Any,
) -> Any:
    """Desired yaw rate, eq. (26), with den = vp cos(psi_e) (singular at 0; guarded by the caller)."""
    return psi_d_dot + (-vp_dot * sin_e - F2_hat / m22 - Q1 - g.k3 * alpha_ve - ye / m22) / den


def F2_hat_dot(g: Gains, opts: Options, alpha_ve: Any, vp: Any, cos_e: Any, S2_: Any) -> Any:
    """Adaptive law of F2, gain gamma2: eq. (31) as printed ('paper'), or with vp cos(psi_e) S2 added ('corrected').

    The added term cancels, in V6_dot, the residual S2 vp cos(psi_e) (F2 - F2_hat)
    that the certainty-equivalent Q2_dot leaves (see symbolic.prove).
    """
    if opts.variant == "paper":
        return g.gamma2 * alpha_ve
    return g.gamma2 * (alpha_ve + vp * cos_e * S2_)


def Q2(m22: float, m33: float, alpha_ve: Any, vp: Any, cos_e: Any) -> Any:
    """Q2 = m22 alpha_ve vp cos(psi_e)/m33, below eq. (35)."""
    return m22 * alpha_ve * vp * cos_e / m33


def S2(g: Gains, m33: float, re: Any, F3_hat: Any, tau_r: Any, Q2_: Any) -> Any:
    """Yaw sliding surface S2 = c2 re + (F3_hat + tau_r)/m33 + Q2, eq. (35)."""
    return g.c2 * re + (F3_hat + tau_r) / m33 + Q2_


def F3_hat_dot(g: Gains, re: Any, S2_: Any) -> Any:
    """Adaptive law of F3, eq. (43), with adaptation gain gamma3 (1 in the paper)."""
    return g.gamma3 * (re + g.c2 * S2_)


def T2(
    m: Backend,
    g: Gains,
    opts: Options,
    m33: float,
    F3_hat: Any,
    tau_r: Any,
    F3_hat_dot_: Any,
    re: Any,
    Q2_dot: Any,
    S2_: Any,
) -> Any:
    """tau_r_dot = -c2 (F3_hat + tau_r) - F3_hat_dot - m33 re - m33 Q2_dot - ks2 sgn(S2) - ws2 S2, eq. (41)."""
    return -g.c2 * (F3_hat + tau_r) - F3_hat_dot_ - m33 * re - m33 * Q2_dot - g.ks2 * switch(m, opts, S2_) - g.ws2 * S2_


def certainty_equivalent_rates(m: Backend, cfg: Config, s: Signals, v_dot: Any = None) -> dict[Any, Any]:
    """Measured rates plus the sway acceleration Q2_dot needs: v_dot = F2_hat/m22 by default.

    By model (1), m22 v_dot = -m11 u r - d22 v + tau_w2 = F2 exactly: the paper
    lumps all of it into the unknown F2. Q2 depends on v (through alpha_ve), so
    Q2_dot contains v_dot, i.e. F2; certainty equivalence puts the estimate F2_hat
    in its place. Pass ``v_dot`` (e.g. the true F2/m22 in the proof) to override.
    """
    rates = measured_rates(m, s)
    rates[s.v] = s.F2_hat / cfg.vehicle.m22 if v_dot is None else v_dot
    return rates


@dataclass(frozen=True)
class LawQuantities:
    """Every named quantity of the law at one set of signals."""

    psi_d: Any
    vp: Any
    vp_dot: Any
    psi_d_dot: Any
    sin_e: Any
    cos_e: Any
    psi_e: Any
    xe: Any
    ye: Any
    xe_dot: Any
    ye_dot: Any
    E: Any
    alpha_v: Any
    ud: Any
    alpha_vd: Any
    ue: Any
    alpha_ve: Any
    S1: Any
    F1_hat_dot: Any
    T1: Any
    Q1: Any
    rd: Any
    re: Any
    Q2: Any
    Q2_dot: Any
    S2: Any
    F2_hat_dot: Any
    F3_hat_dot: Any
    T2: Any
    vp_raw: Any
    vp_sq: Any  # vp_raw^2 before the root: the status flag tests it
    rd_den_raw: Any
    yaw_gain: Any
    # Status indicators (symbolic.guards.STATUS_FLAGS) at these signals, i.e.
    # saturation of the ctrl given; the generated step_status reports them for
    # the inputs about to be applied (ctrl_next) instead.
    flags: tuple[Any, Any, Any, Any]

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _projected(m: Backend, o: Options, F_hat: Any, rate: Any, bound: float) -> Any:
    """The adaptive law's rate, projected onto [-bound, bound] where options.projection (and guards) say so.

    T1 (21) and T2 (41) hold the estimate's actual rate, so they get the projected one.
    """
    return guards.project_rate(m, F_hat, rate, bound) if guards.projects(o) else rate


def law_quantities(
    m: Backend, cfg: Config, s: Signals, v_dot: Any = None, alpha_vd_term: AlphaVdTerm | None = None
) -> LawQuantities:
    """Compose the law (7)-(43) at signals ``s``; ``v_dot`` as in :func:`certainty_equivalent_rates`.

    ``alpha_vd_term`` (None: the paper's law) adds a term h to alpha_vd (9),
    whose rate joins Q1 (the rate of the part of -alpha_vd beyond v): the
    heading term of candidate (b) in docs/forward.md, measured and not kept.

    With ``cfg.options.guards`` the floors of :mod:`symbolic.guards` apply to
    vp and to rd's divisor, the controller-state rates stop at the actuator
    limits and (with ``options.projection``) the estimates' rates are projected
    onto their intervals; without, this is the paper's law exactly (with the
    adaptation gains gamma_i; 1 is the paper's).
    """
    p, g, o = cfg.vehicle, cfg.gains, cfg.options
    known = measured_rates(m, s)
    dt = m.time_derivative

    psi_d = reference.psi_d(m, s.xd_dot, s.yd_dot)
    vp_raw = reference.vp(m, s.xd_dot, s.yd_dot)
    vp_sq = reference.vp_squared(s.xd_dot, s.yd_dot)
    vp = reference.vp(m, s.xd_dot, s.yd_dot, o.vp_min) if o.guards else vp_raw
    vp_dot = dt(vp, known)
    cos_d, sin_d = reference.course_sincos(s.xd_dot, s.yd_dot, vp)
    psi_d_dot = reference.psi_d_dot(m, cos_d, sin_d, known)
    sin_e, cos_e = reference.heading_error_sincos(m, s.psi, cos_d, sin_d)
    xe, ye = reference.tracking_errors(m, s.x, s.y, s.psi, s.xd, s.yd)
    xe_dot, ye_dot = dt(xe, known), dt(ye, known)

    # Step 1, (7)-(10)
    E_ = E(m, xe, ye)
    av = alpha_v(vp, sin_e)
    ud_ = ud(g, vp, cos_e, xe, E_)
    avd = alpha_vd(g, s.v, ye, E_)
    h = None if alpha_vd_term is None else alpha_vd_term(m, vp, sin_e, cos_e)
    if h is not None:
        avd = avd + h
    ue = s.u - ud_
    ave = av - avd

    # Step 2, (15)-(23)
    S1_ = S1(g, p.m11, ue, s.F1_hat, s.tau_u, xe)
    F1d = _projected(m, o, s.F1_hat, F1_hat_dot(g, ue, S1_), o.F1_hat_max)
    T1_ = T1(m, g, o, p.m11, s.F1_hat, s.tau_u, F1d, xe_dot, ue, S1_)

    # Step 3, (25)-(27): Q1 is the rate of the k2 ye/E part of -alpha_vd.
    Q1 = dt(g.k2 * ye / E_ if h is None else g.k2 * ye / E_ - h, known)
    den_raw = vp * cos_e
    den = guards.signed_floor(m, den_raw, o.rd_den_min) if o.guards else den_raw
    rd_ = rd(g, p.m22, psi_d_dot, vp_dot, sin_e, den, s.F2_hat, Q1, ave, ye)
    re = s.r - rd_

    # Step 4, (35)-(43)
    Q2_ = Q2(p.m22, p.m33, ave, vp, cos_e)
    Q2_dot = dt(Q2_, certainty_equivalent_rates(m, cfg, s, v_dot))
    S2_ = S2(g, p.m33, re, s.F3_hat, s.tau_r, Q2_)
    F2d = _projected(m, o, s.F2_hat, F2_hat_dot(g, o, ave, vp, cos_e, S2_), o.F2_hat_max)
    F3d = _projected(m, o, s.F3_hat, F3_hat_dot(g, re, S2_), o.F3_hat_max)
    T2_ = T2(m, g, o, p.m33, s.F3_hat, s.tau_r, F3d, re, Q2_dot, S2_)

    # Applied rates: the paper's where no input is saturated.
    T1_, T2_, F1d, F2d, F3d = guards.anti_windup_rates(m, o, s.tau_u, s.tau_r, (T1_, T2_, F1d, F2d, F3d))
    # By (33), re_dot = (F3 + tau_r)/m33 with F3 containing -m33 rd_dot; rd
    # depends on r (r_dot holds tau_r/m33) and on F2_hat (whose 'corrected'
    # rate holds S2, so tau_r/m33): the real coefficient of tau_r is this
    # ratio over m33. symbolic.wellposed derives it in general; a test ties the two.
    yaw_gain = 1 - m.partial(rd_, s.r) - p.m33 * m.partial(rd_, s.F2_hat) * m.partial(F2d, s.tau_r)
    flags = guards.status_flags(m, o, vp_sq, den_raw, yaw_gain, cos_e, s.tau_u, s.tau_r)

    return LawQuantities(
        psi_d=psi_d,
        vp=vp,
        vp_dot=vp_dot,
        psi_d_dot=psi_d_dot,
        sin_e=sin_e,
        cos_e=cos_e,
        psi_e=reference.psi_e(m, sin_e, cos_e),
        xe=xe,
        ye=ye,
        xe_dot=xe_dot,
        ye_dot=ye_dot,
        E=E_,
        alpha_v=av,
        ud=ud_,
        alpha_vd=avd,
        ue=ue,
        alpha_ve=ave,
        S1=S1_,
        F1_hat_dot=F1d,
        T1=T1_,
        Q1=Q1,
        rd=rd_,
        re=re,
        Q2=Q2_,
        Q2_dot=Q2_dot,
        S2=S2_,
        F2_hat_dot=F2d,
        F3_hat_dot=F3d,
        T2=T2_,
        vp_raw=vp_raw,
        vp_sq=vp_sq,
        rd_den_raw=den_raw,
        yaw_gain=yaw_gain,
        flags=flags,
    )


@dataclass(frozen=True)
class ControllerStep:
    """One controller period: the state after it, the status flags, the rates applied, the quantities behind them."""

    #: The whole controller state after the step, in the order of symbolic.signals.controller_state(cfg).
    ctrl_next: tuple[Any, ...]
    #: 1/0 indicators in the order of symbolic.guards.status_flag_names(options), for the inputs about to be applied.
    flags: tuple[Any, ...]
    #: (T1, T2, F1_hat_dot, F2_hat_dot, F3_hat_dot) of the mode applied (the paper's law's without options.forward).
    rates: tuple[Any, Any, Any, Any, Any]
    #: The rate of every continuous state entry (symbolic.signals.continuous_state(cfg), its order): ``rates``, then
    #: those of the approach's integrals (held while tracking); the rhs's ctrl_dot.
    state_rates: tuple[Any, ...]
    law: LawQuantities
    #: The approach law and the supervisor's predicates (None without options.forward).
    approach: forward.ApproachQuantities | None
    #: The supervisor's mode of this step, 1 track / 0 approach, as stored in ctrl_next (None without options.forward).
    mode: Any
    #: What the law and the supervisor ran on: the signals given, or their prediction (options.delay_steps > 0).
    signals: Signals

    @property
    def tau(self) -> tuple[Any, Any]:
        """(tau_u, tau_r) to apply until the next step: the integrated inputs after it."""
        return (self.ctrl_next[0], self.ctrl_next[1])


def controller_step(
    m: Backend,
    cfg: Config,
    s: Signals,
    extra: Sequence[Any],
    dt: Any,
    *,
    box: PredictionBox | None = None,
    alpha_vd_term: AlphaVdTerm | None = None,
    tau_w: Sequence[Any] = predictor.ZERO_DISTURBANCE,
) -> ControllerStep:
    """One period of the controller: predict, supervise and run the law, take the Euler step, shift the history.

    ``extra``: the controller state beyond CTRL, in the order of
    symbolic.signals.extra_state(cfg) (empty for the paper's law). The one
    composition of every option:

    1. options.delay_steps = N > 0: the measured eta, nu of ``s`` are
       predicted over the N periods of the history in ``extra``
       (symbolic.predictor.controller_signals, within ``box``, the C API's
       input domain); everything below runs on that prediction;
    2. options.forward: the supervisor (symbolic.forward) picks this period's
       mode from the stored one and the signals, and the mode's rates are
       applied (:func:`_supervised_step`); else the paper's law's;
    3. ctrl_next = ctrl + dt rates (explicit Euler, clamped into the state's box);
    4. the history drops its oldest period and appends (tau_u, tau_r) of
       ctrl_next with ``dt``: what the vehicle applies until the next step.

    With forward = false and delay_steps = 0 this is the paper's law's
    step exactly, the graph codegen has always emitted.
    ``alpha_vd_term``: as in :func:`law_quantities` (None: the paper's law);
    ``tau_w``: disturbances the prediction holds over the horizon (none: the
    nominal model (1), what the generated C runs; docs/delay.md measured others).
    """
    names = extra_state(cfg)
    if len(extra) != len(names):
        raise ValueError(f"extra controller state: need {len(names)} value(s) {names}, got {len(extra)}")
    n_fwd = len(forward_state(cfg))
    history = predictor.history_from_vector(list(extra[n_fwd:]), cfg.options.delay_steps)
    core = _supervised_step(m, cfg, s, tuple(extra[:n_fwd]), dt, alpha_vd_term)
    if not history:
        return core
    if box is None:
        raise ValueError(
            "options.delay_steps > 0: controller_step needs the prediction's box (the C API's input domain)"
        )
    sig = predictor.controller_signals(m, cfg, box, s, history, tau_w)
    core = _evaluated_at(m, s, sig, core)
    nxt = predictor.shifted_history(history, core.ctrl_next[0], core.ctrl_next[1], dt)
    return dataclasses.replace(core, ctrl_next=(*core.ctrl_next, *predictor.history_vector(nxt)), signals=sig)


def _evaluated_at(m: Backend, s: Signals, sig: Signals, step: ControllerStep) -> ControllerStep:
    """``step``, built and differentiated on the symbols of ``s``, evaluated at the signals ``sig``.

    The law's derivatives are taken with respect to its input symbols
    (Backend.time_derivative), so a predicted state, an expression, enters by
    substitution, once for every quantity of the step.
    """
    values = {
        getattr(s, f.name): getattr(sig, f.name)
        for f in fields(Signals)
        if getattr(sig, f.name) is not getattr(s, f.name)
    }
    parts: dict[str, Any] = {
        "ctrl_next": step.ctrl_next,
        "flags": step.flags,
        "rates": step.rates,
        "state_rates": step.state_rates,
        "mode": () if step.mode is None else (step.mode,),
        **{f"law.{k}": v for k, v in step.law.as_dict().items()},
        **({} if step.approach is None else {f"approach.{k}": v for k, v in step.approach.as_dict().items()}),
    }
    flat, where = [], []
    for key, value in parts.items():
        items = tuple(value) if isinstance(value, tuple) else (value,)
        where.append((key, isinstance(value, tuple), len(items)))
        flat += items
    out = iter(m.substitute(flat, values))
    got = {}
    for key, is_tuple, n in where:
        vals = tuple(next(out) for _ in range(n))
        got[key] = vals if is_tuple else vals[0]
    sub = lambda prefix: {k.split(".", 1)[1]: v for k, v in got.items() if k.startswith(prefix)}  # noqa: E731
    approach = None if step.approach is None else forward.ApproachQuantities(**sub("approach."))
    mode = got["mode"][0] if got["mode"] else None
    return ControllerStep(
        got["ctrl_next"],
        got["flags"],
        got["rates"],
        got["state_rates"],
        LawQuantities(**sub("law.")),
        approach,
        mode,
        sig,
    )


def _supervised_step(
    m: Backend, cfg: Config, s: Signals, fwd: tuple[Any, ...], dt: Any, alpha_vd_term: AlphaVdTerm | None
) -> ControllerStep:
    """ctrl_next = ctrl + dt ctrl_dot at signals ``s`` (explicit Euler, clamped into the state's box), with the flags.

    ``fwd``: the supervisor's state (symbolic.signals.forward_state(cfg)).
    Without options.forward this is the paper's law's step exactly. With it,
    the supervisor picks this period's mode from the stored one and the
    signals, then integrates that mode's rates: tau_u, tau_r are states of
    both modes, so a switch changes their rates, never their values, and tau
    stays continuous; the states of the mode not applied are held.
    """
    o = cfg.options
    q = law_quantities(m, cfg, s, alpha_vd_term=alpha_vd_term)
    ctrl = [getattr(s, n) for n in CTRL]
    track = (q.T1, q.T2, q.F1_hat_dot, q.F2_hat_dot, q.F3_hat_dot)
    if not o.forward:
        nxt = guards.euler_step(m, o, ctrl, track, dt)
        flags = guards.status_flags(m, o, q.vp_sq, q.rd_den_raw, q.yaw_gain, q.cos_e, nxt[0], nxt[1])
        return ControllerStep(tuple(nxt), tuple(flags), track, track, q, None, None, s)
    warm = cfg.forward.warm_start
    F1_int, F3_int = (s.F1_hat, s.F3_hat) if warm else (fwd[1], fwd[2])
    aq = forward.approach_quantities(m, cfg, s, q, F1_int, F3_int)
    mode = forward.next_mode(m, fwd[0], aq.enters, aq.leaves)
    tracking = forward.in_track(mode)
    T1a, T2a, I1, I3 = aq.rates
    approach = (T1a, T2a, I1, 0, I3) if warm else (T1a, T2a, 0, 0, 0)
    rates = tuple(m.if_else(tracking, a, b) for a, b in zip(track, approach, strict=True))
    nxt = guards.euler_step(m, o, ctrl, rates, dt)
    flags = guards.supervised_flags(
        m, guards.status_flags(m, o, q.vp_sq, q.rd_den_raw, q.yaw_gain, q.cos_e, nxt[0], nxt[1]), tracking
    )
    if warm:
        return ControllerStep((*nxt, mode), flags, rates, rates, q, aq, mode, s)  # type: ignore[arg-type]
    held = (m.if_else(tracking, 0, I1), m.if_else(tracking, 0, I3))
    integrals = guards.euler_step_estimates(m, o, (F1_int, F3_int), held, dt, (o.F1_hat_max, o.F3_hat_max))
    return ControllerStep((*nxt, mode, *integrals), flags, rates, (*rates, *held), q, aq, mode, s)  # type: ignore[arg-type]
