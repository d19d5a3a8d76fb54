"""The forward supervisor (options.forward, symbolic/forward.py): each mode, each switch,
and closed loops from hard starts.

Single steps evaluate the step of symbolic.law.controller_step as a CasADi
Function at chosen states; the closed loops roll one period (that step and
the RK4 plant of validation.sim.plant, the paper's 10 % heavier vehicle with
the constant part of (45), no noise) with CasADi's mapaccum, dt = 0.05 s.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from symbolic.backend import CASADI
from symbolic.config import Config
from symbolic.forward import TRACKING_MIN
from symbolic.guards import status_flag_names
from symbolic.law import controller_step
from symbolic.signals import (
    CTRL,
    FORWARD_INTEGRALS,
    FORWARD_STATE,
    Signals,
    controller_state,
    extra_state,
)
from validation.sim.plant import PlantSpec, plant_step
from validation.sim.references import circle

pytestmark = pytest.mark.symbolic

FORWARD = Config().with_options(forward=True)
WARM = dataclasses.replace(FORWARD, forward=dataclasses.replace(FORWARD.forward, warm_start=True))
FP = FORWARD.forward
DT = 0.05
VP = 1.0  # m/s, the straight reference's speed


def step_function(cfg: Config) -> ca.Function:
    """step(eta, nu, ctrl, ref, dt) -> (ctrl_next, tau, flags) from controller_step."""
    n = len(controller_state(cfg))
    eta, nu, ctrl, ref, dt = (
        ca.SX.sym("eta", 3),
        ca.SX.sym("nu", 3),
        ca.SX.sym("ctrl", n),
        ca.SX.sym("ref", 6),
        ca.SX.sym("dt"),
    )
    s = Signals.from_vectors(eta, nu, ctrl, ref)
    st = controller_step(CASADI, cfg, s, [ctrl[len(CTRL) + i] for i in range(n - len(CTRL))], dt)
    return ca.Function(
        "step", [eta, nu, ctrl, ref, dt], [ca.vertcat(*st.ctrl_next), ca.vertcat(*st.tau), ca.vertcat(*st.flags)]
    )


STEP = {"cold": step_function(FORWARD), "warm": step_function(WARM)}
LINE_REF = np.array([0.0, 0.0, VP, 0.0, 0.0, 0.0])  # reference at the origin heading +x at vp, no acceleration
MODE = len(CTRL)  # index of `tracking` in the controller state


def one_step(
    kind: str,
    pose: tuple[float, float, float],
    nu: tuple[float, float, float],
    tracking: float,
    dt: float = DT,
    ctrl: tuple[float, ...] = (0.0,) * 5,
) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    cfg = FORWARD if kind == "cold" else WARM
    n_extra = len(extra_state(cfg)) - 1
    nxt, tau, flags = STEP[kind](pose, nu, [*ctrl, tracking, *([0.0] * n_extra)], LINE_REF, dt)
    return (
        np.asarray(nxt).ravel(),
        np.asarray(tau).ravel(),
        dict(zip(status_flag_names(cfg.options), np.asarray(flags).ravel())),
    )


def test_state_layout_extends_ctrl_only_with_forward():
    assert controller_state(Config()) == CTRL
    assert controller_state(FORWARD) == CTRL + FORWARD_STATE + FORWARD_INTEGRALS
    assert controller_state(WARM) == CTRL + FORWARD_STATE
    assert (
        status_flag_names(Config().options)[-1] == "saturated" and status_flag_names(FORWARD.options)[-1] == "approach"
    )


@pytest.mark.parametrize("variant", ["paper", "corrected"])
def test_forward_false_step_is_todays_emitted_step(variant):
    # Contract: with forward = false, controller_step builds the very graph the generator emits today
    # (generated/ stays byte-identical when codegen composes the step from it): same CasADi C text.
    from codegen.functions import IN_NAMES, _function, step_status_function

    cfg = Config().with_options(variant=variant)
    s, vecs = Signals.casadi()
    dt = ca.SX.sym("dt")
    st = controller_step(CASADI, cfg, s, (), dt)
    ours = _function(
        "uuv_dsmc_step_status",
        [vecs[n] for n in IN_NAMES] + [dt],
        [list(st.ctrl_next), list(st.tau), list(st.flags)],
        IN_NAMES + ["dt"],
        ["ctrl_next", "tau", "flags"],
    )
    texts = []
    for f in (step_status_function(cfg), ours):
        cg = ca.CodeGenerator("x.c")
        cg.add(f)
        texts.append(cg.dump())
    assert texts[0] == texts[1]


# --- each switch, one step ---------------------------------------------------------------------

INSIDE = {"pose": (0.0, 0.0, 0.0), "nu": (VP, 0.0, 0.0)}  # on the reference, along its course, at its speed


@pytest.mark.parametrize("kind", ["cold", "warm"])
def test_approach_hands_over_inside_the_region(kind):
    nxt, _, flags = one_step(kind, INSIDE["pose"], INSIDE["nu"], tracking=0.0)
    assert nxt[MODE] == 1.0 and flags["approach"] == 0.0


# Each condition of the handover violated alone, by a margin well above rounding (1e-3 of its scale).
OUTSIDE_HANDOVER = {
    "heading": ((0.0, 0.0, FP.psi_on + 1e-3), (VP, 0.0, 0.0)),
    "distance": ((-(FP.e_on + 1e-3), 0.0, 0.0), (VP, 0.0, 0.0)),
    "lead": ((FP.lead_on + 1e-3, 0.0, 0.0), (VP, 0.0, 0.0)),
    "speed": ((0.0, 0.0, 0.0), (VP - FP.speed_on - 1e-3, 0.0, 0.0)),
}


@pytest.mark.parametrize("why", list(OUTSIDE_HANDOVER))
def test_approach_stays_outside_the_handover_region(why):
    pose, nu = OUTSIDE_HANDOVER[why]
    nxt, _, flags = one_step("cold", pose, nu, tracking=0.0)
    assert nxt[MODE] == 0.0 and flags["approach"] == 1.0


def test_track_holds_in_the_hysteresis_band():
    # Outside the handover region (heading and distance) but inside the region track keeps.
    psi, e = 0.5 * (FP.psi_on + FP.psi_off), 0.5 * (FP.e_on + FP.e_off)
    nxt, _, flags = one_step("cold", (-e, 0.0, psi), (VP, 0.0, 0.0), tracking=1.0)
    assert nxt[MODE] == 1.0 and flags["approach"] == 0.0
    nxt0, _, _ = one_step("cold", (-e, 0.0, psi), (VP, 0.0, 0.0), tracking=0.0)
    assert nxt0[MODE] == 0.0  # the same state from approach does not hand over: that is the hysteresis


@pytest.mark.parametrize(
    "pose",
    [(0.0, 0.0, FP.psi_off + 1e-3), (-(FP.e_off + 1e-3), 0.0, 0.0), (0.0, 0.0, math.pi)],
    ids=["heading", "distance", "facing away"],
)
def test_track_returns_to_approach_outside_its_region(pose):
    nxt, _, flags = one_step("cold", pose, (VP, 0.0, 0.0), tracking=1.0)
    assert nxt[MODE] == 0.0 and flags["approach"] == 1.0


def test_a_stored_mode_reads_by_threshold_and_is_written_exactly():
    # The C state may be written from outside; anything >= TRACKING_MIN is track, the step writes exactly 0 or 1.
    for stored, want in ((TRACKING_MIN, 1.0), (np.nextafter(TRACKING_MIN, 0.0), 1.0), (0.7, 1.0)):
        nxt, _, _ = one_step("cold", INSIDE["pose"], INSIDE["nu"], tracking=stored)
        assert nxt[MODE] == want
    nxt, _, _ = one_step("cold", (0.0, 0.0, 2.0), (VP, 0.0, 0.0), tracking=np.nextafter(TRACKING_MIN, 0.0))
    assert nxt[MODE] == 0.0


@pytest.mark.parametrize("kind", ["cold", "warm"])
def test_tau_is_continuous_across_a_switch(kind):
    # At a state inside the handover region, stored approach switches to track and stored track stays:
    # the two steps apply different rates to the same tau, so their outputs differ by dt times the rates'
    # difference and tend to tau as dt -> 0. Ratio of the jumps at dt = 1e-2 and 1e-5: 1000 up to the
    # rates' own dependence on dt (none) and rounding (relative 1e-12 of tau's 100 N).
    ctrl = (100.0, -5.0, -80.0, 2.0, 3.0)
    jumps = []
    for dt in (1e-2, 1e-5):
        t_app = one_step(kind, INSIDE["pose"], INSIDE["nu"], 0.0, dt, ctrl)[1]
        t_trk = one_step(kind, INSIDE["pose"], INSIDE["nu"], 1.0, dt, ctrl)[1]
        np.testing.assert_allclose(t_app, t_trk, rtol=0, atol=1e-12 * 100 + 0)  # both hand over: same mode, same tau
        t_stay = one_step(kind, (0.0, 0.0, 2.0), INSIDE["nu"], 0.0, dt, ctrl)[1]  # approach kept
        t_back = one_step(kind, (0.0, 0.0, 2.0), INSIDE["nu"], 1.0, dt, ctrl)[1]  # track -> approach
        np.testing.assert_allclose(t_stay, t_back, rtol=0, atol=1e-12 * 100)
        jumps.append(np.abs(t_trk - np.array(ctrl[:2])).max())
    assert jumps[1] < 1e-3 * jumps[0] * (1 + 1e-6)


def test_estimates_are_held_in_approach_and_the_integrals_while_tracking():
    ctrl = (100.0, -5.0, -80.0, 2.0, 3.0)
    n_extra = len(FORWARD_INTEGRALS)
    far = ((-20.0, 5.0, 1.0), (0.5, 0.1, 0.0))
    nxt = np.asarray(STEP["cold"](*far, [*ctrl, 0.0, 10.0, -4.0], LINE_REF, DT)[0]).ravel()
    assert nxt[MODE] == 0.0 and tuple(nxt[2:5]) == ctrl[2:5] and tuple(nxt[MODE + 1 :]) != (10.0, -4.0)
    nxt = np.asarray(STEP["cold"](*INSIDE.values(), [*ctrl, 1.0, 10.0, -4.0], LINE_REF, DT)[0]).ravel()
    assert nxt[MODE] == 1.0 and tuple(nxt[MODE + 1 :]) == (10.0, -4.0) and len(nxt) == len(CTRL) + 1 + n_extra
    warm = np.asarray(STEP["warm"](*far, [*ctrl, 0.0], LINE_REF, DT)[0]).ravel()
    assert warm[3] == ctrl[3] and (warm[2], warm[4]) != (ctrl[2], ctrl[4])  # F2_hat held, F1_hat, F3_hat integrate


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_at_a_right_angle_the_papers_divisor_is_not_used(sign):
    # |psi_e| = pi/2: vp cos(psi_e) = 0, the paper's rd (26) is singular (guarded). The supervisor is in
    # approach there from either mode, and SINGULAR_GUARD, which describes the paper's law, is not raised.
    for tracking in (0.0, 1.0):
        nxt, tau, flags = one_step("cold", (0.0, 0.0, sign * math.pi / 2), (VP, 0.0, 0.0), tracking)
        assert nxt[MODE] == 0.0 and flags["singular_guard"] == 0.0 and np.all(np.isfinite(tau))


# --- closed loops from hard starts -------------------------------------------------------------


def line(t: np.ndarray) -> np.ndarray:
    """Straight reference xd = vp t, yd = 0 at vp: (n, 6)."""
    return np.column_stack([VP * t, 0 * t, VP + 0 * t, 0 * t, 0 * t, 0 * t])


@dataclasses.dataclass
class Roll:
    t: np.ndarray  # times after each period
    X: np.ndarray  # plant state after each period
    mode: np.ndarray  # tracking after each period
    ref: np.ndarray  # reference at those times
    paper: bool

    @property
    def e(self) -> np.ndarray:
        return np.hypot(self.X[:, 0] - self.ref[:, 0], self.X[:, 1] - self.ref[:, 1])

    @property
    def cos_e(self) -> np.ndarray:
        psi_d = np.arctan2(self.ref[:, 3], self.ref[:, 2])
        return np.cos(self.X[:, 2] - psi_d)

    @property
    def switches(self) -> int:
        return np.count_nonzero(np.diff(np.concatenate([[0.0], self.mode])))


def roll(cfg: Config, pose: tuple[float, float, float], ref, duration: float) -> Roll:
    """The closed loop from ``pose`` at rest, zero controller state, for ``duration`` s."""
    nx = len(controller_state(cfg))
    z, r, t = ca.SX.sym("z", 6 + nx), ca.SX.sym("r", 6), ca.SX.sym("t")
    s = Signals.from_vectors(z[0:3], z[3:6], z[6 : 6 + len(CTRL)], r)
    st = controller_step(CASADI, cfg, s, [z[6 + len(CTRL) + i] for i in range(nx - len(CTRL))], DT)
    X = plant_step(CASADI, PlantSpec.paper(cfg.vehicle), [z[i] for i in range(6)], list(st.tau), (0.0, 0.0, 0.0), t, DT)
    n = int(round(duration / DT))
    F = ca.Function("period", [z, r, t], [ca.vertcat(*X, *st.ctrl_next)]).mapaccum("roll", n)
    times = np.arange(n) * DT
    Z = np.asarray(F(np.concatenate([pose, np.zeros(3 + nx)]), ref(times).T, times[None, :])).T
    mode = Z[:, 6 + MODE] if cfg.options.forward else np.zeros(n)
    return Roll(times + DT, Z[:, :6], mode, ref(times + DT), not cfg.options.forward)


# Tolerances: the plant is the paper's 10 % heavier vehicle with (45)'s constant part and no noise;
# on the line the paper's law settles to 0.2-0.27 m in 300 s (its estimates adapt slowly, gamma_i = 1),
# so e < 0.5 m (the campaign's converged threshold) over the last quarter is a pass with margin;
# forward means cos(psi_e) > 0.9 (|psi_e| < 26 deg: the crab angle against (45)'s sway part is ~0.2 rad).
STARTS = {
    "on the reference, facing along": 0.0,
    "facing exactly away": math.pi,
    "at psi_e = +pi/2": math.pi / 2,
    "at psi_e = -pi/2": -math.pi / 2,
}


@pytest.mark.parametrize("start", list(STARTS))
def test_forward_from_hard_starts_on_the_line(start):
    run = roll(FORWARD, (0.0, 0.0, STARTS[start]), line, 300.0)
    last = slice(3 * len(run.t) // 4, None)
    assert run.switches == 1 and run.mode[-1] == 1.0  # one handover, no switch back
    assert run.e[last].max() < 0.5
    assert run.cos_e[last].min() > 0.9
    # Bow first throughout: the approach never backs up (u >= 0 up to the start at rest, 1e-3 m/s of rounding
    # and lag) and the paper's law only ever runs facing along (|psi_e| <= psi_off, its divisor away from 0).
    assert run.X[:, 3].min() > -1e-3
    assert run.cos_e[run.mode > 0].min() >= math.cos(FP.psi_off)


def test_the_papers_law_ends_stern_first_from_the_start_facing_away():
    # The contrast the supervisor exists for (docs/proof_report.md, "Zero set of V6").
    run = roll(Config(), (0.0, 0.0, math.pi), line, 300.0)
    last = slice(3 * len(run.t) // 4, None)
    assert run.e[last].max() < 0.5 and run.cos_e[last].max() < -0.9


def test_forward_facing_away_on_the_circle():
    # Curved reference (the paper's circle, R = 100 m): the start facing away behind the reference point.
    ref = circle().ref
    psi_d0 = math.atan2(ref(0.0)[0, 3], ref(0.0)[0, 2])
    x0, y0 = ref(0.0)[0, 0:2] - 5.0 * np.array([math.cos(psi_d0), math.sin(psi_d0)])
    run = roll(FORWARD, (x0, y0, psi_d0 + math.pi), ref, 300.0)
    last = slice(3 * len(run.t) // 4, None)
    assert run.switches == 1 and run.e[last].max() < 0.5 and run.cos_e[last].min() > 0.9
