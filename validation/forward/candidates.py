"""The controllers docs/forward.md compares, each as one CasADi step Function built from symbolic/.

Every candidate is the step of :func:`symbolic.law.controller_step` (the
law and the supervisor written once over a backend), so what is measured
here is what the proof and the generated C come from:

* ``paper``: the paper's law exactly (options.forward false);
* ``supervisor``: options.forward true, symbolic/forward.py's approach mode
  and handover, with any ``[forward]`` parameters overridden;
* ``heading``: candidate (b), a heading term h = beta vp (1 - cos psi_e) added
  to alpha_vd (9), so that the reversed motion (psi_e = pi, where h = 2 beta vp)
  leaves the zero set of V6; no mode, no extra state.

The Function's signature is the shim's (csrc/shim_api.h): step(eta[3], nu[3],
ctrl[5 + extra], ref[6], dt) -> (ctrl_next, tau[2], flags).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca

from codegen.reciprocals import reciprocal_divisions
from symbolic import guards
from symbolic.backend import CASADI, Backend
from symbolic.config import Config
from symbolic.law import controller_step
from symbolic.signals import CTRL, FORWARD_STATE, Signals, controller_state, extra_state

__all__ = ["Candidate", "KINDS", "parse_candidate", "heading_term"]

#: Candidate kind -> what it is.
KINDS = {
    "paper": "the paper's law (options.forward = false)",
    "supervisor": "options.forward = true: line-of-sight approach, handover to the paper's law (symbolic/forward.py)",
    "heading": "candidate (b): alpha_vd + beta vp (1 - cos psi_e), rate in Q1 (symbolic.law alpha_vd_term)",
}


def heading_term(beta: float):
    """h(m, vp, sin_e, cos_e) = beta vp (1 - cos psi_e): 0 going forward (to second order), 2 beta vp astern."""

    def h(m: Backend, vp: Any, sin_e: Any, cos_e: Any) -> Any:
        return beta * vp * (1 - cos_e)

    return h


@dataclass(frozen=True)
class Candidate:
    """A named controller: its kind and parameters (``[forward]`` overrides, or ``beta`` for ``heading``)."""

    name: str
    kind: str
    params: tuple[tuple[str, float | bool], ...] = field(default=())

    def config(self, cfg: Config) -> Config:
        """The controller configuration of this candidate on a run's ``cfg`` (its variant kept)."""
        if self.kind != "supervisor":
            return cfg
        fw = replace(cfg.forward, **dict(self.params))
        return replace(cfg.with_options(forward=True), forward=fw)

    def extra(self, cfg: Config) -> tuple[str, ...]:
        return extra_state(self.config(cfg))

    def mode_index(self, cfg: Config) -> int:
        """Index of the supervisor's mode in the controller state (-1: no mode)."""
        names = controller_state(self.config(cfg))
        return names.index(FORWARD_STATE[0]) if FORWARD_STATE[0] in names else -1

    def step_function(self, cfg: Config, name: str) -> ca.Function:
        """``name(eta, nu, ctrl, ref, dt) -> (ctrl_next, tau, flags)`` for this candidate on ``cfg``."""
        c = self.config(cfg)
        s, vecs = Signals.casadi()
        n_extra = len(extra_state(c))
        ctrl = ca.SX.sym("ctrl", len(CTRL) + n_extra)
        s = Signals.from_vectors(vecs["eta"], vecs["nu"], ctrl, vecs["ref"])
        dt = ca.SX.sym("dt")
        term = heading_term(dict(self.params)["beta"]) if self.kind == "heading" else None
        st = controller_step(CASADI, c, s, [ctrl[len(CTRL) + i] for i in range(n_extra)], dt, alpha_vd_term=term)
        inputs = [vecs["eta"], vecs["nu"], ctrl, vecs["ref"], dt]
        outs = ca.cse([ca.vertcat(*st.ctrl_next), ca.vertcat(*st.tau), ca.vertcat(*st.flags)])
        outs = reciprocal_divisions(inputs, outs)
        assert len(st.flags) == len(guards.status_flag_names(c.options))
        return ca.Function(name, inputs, outs, ["eta", "nu", "ctrl", "ref", "dt"], ["ctrl_next", "tau", "flags"])


def parse_candidate(text: str) -> Candidate:
    """``NAME=KIND[:key=value,...]`` or ``KIND[:...]`` -> Candidate; ValueError naming what is wrong.

    Examples: ``paper``, ``supervisor``, ``wide=supervisor:e_on=4,psi_on=0.5``, ``warm=supervisor:warm_start=true``,
    ``heading:beta=1``.
    """
    name, _, rest = text.partition("=") if "=" in text.split(":", 1)[0] else ("", "", text)
    kind, _, params = rest.partition(":")
    if kind not in KINDS:
        raise ValueError(f"candidate {text!r}: kind {kind!r} is not one of {', '.join(KINDS)}")
    pairs = []
    for item in filter(None, params.split(",")):
        key, eq, value = item.partition("=")
        if not eq:
            raise ValueError(f"candidate {text!r}: parameter {item!r} needs the form key=value")
        if value in ("true", "false"):
            pairs.append((key, value == "true"))
            continue
        try:
            pairs.append((key, float(value)))
        except ValueError:
            raise ValueError(f"candidate {text!r}: {key} = {value!r} is neither a number nor true/false") from None
    if kind == "heading" and [k for k, _ in pairs] != ["beta"]:
        raise ValueError(f"candidate {text!r}: heading takes exactly one parameter, beta (e.g. heading:beta=1)")
    if kind == "paper" and pairs:
        raise ValueError(f"candidate {text!r}: paper takes no parameters")
    cand = Candidate(name or text, kind, tuple(pairs))
    if kind == "supervisor":
        try:
            cand.config(Config())  # validates the [forward] overrides (names, ranges, hysteresis)
        except TypeError as exc:
            raise ValueError(f"candidate {text!r}: {exc}") from None
        except ValueError as exc:
            raise ValueError(f"candidate {text!r}: {exc}") from None
    return cand
