"""What a measurement delay and the predictor's error do to V6 (issue 23), computed on the law and the predictor.

Setting: the plant is at X = (eta, nu); the law reads X_hat = X + delta (delta = the
prediction error, or, uncompensated, X(t - tau) - X(t)); the controller state c =
(tau_u, tau_r, F1_hat, F2_hat, F3_hat) and the reference are the same. V6 is a
function of the true state and c, so only c_dot changes:

    V6_dot = (V6_dot with the law at X) + sum_j g_j (f_j(X_hat) - f_j(X)),
    g = dV6/dc,   f = (T1, T2, F1_hat_dot, F2_hat_dot, F3_hat_dot).

Computed here:

- **D1 (exact).** V6_dot over the proved error dynamics is affine in the
  controller-state rates, with coefficients S1, S2, S1 - F~1/gamma1,
  -F~2/gamma2, S2 - F~3/gamma3 (F~i = Fi - Fi_hat) in the proof's coordinates,
  where F3 (33) holds -m33 rd_dot and rd depends on F2_hat: dV6_dot/dF3 =
  re + c2 S2 (- F3_hat_dot/gamma3) and drd/dF2_hat = -1/(m22 vp cos psi_e), so
  with F3 expanded g_F2 = m33 (re + c2 S2)/(m22 vp cos psi_e) - F~2/gamma2.
- **D2 (order, numeric).** The predictor's one-period map of model (1) has the
  Taylor coefficients of the exact flow through h^4 (Taylor-mode evaluation of
  :func:`symbolic.predictor.predict_state` and Picard iteration of (1), double
  precision): in the nominal undisturbed case delta is the integration error,
  O(h^5) per stored period.
- **D3 (measured).** The law's Lipschitz constants in the measured state: the
  Jacobian of the smooth part of f (sgn terms removed) and of S1, S2 with
  respect to (x, y, psi, u, v, r), sampled over the law's non-singular domain.

Derived from D1 (stated, not machine-checked): the sgn terms of T1, T2 change
only where S_i changes sign between X and X_hat, i.e. where |S_i(X)| <= L_Si |delta|,
so |g_tau . (sgn part)| <= 2 ks_i L_Si |delta|; hence
|sum_j g_j Delta f_j| <= (sum_j |g_j| L_j + 2 ks1 L_S1 + 2 ks2 L_S2) |delta| =: K |delta|,
and V6_dot <= RHS(44) + residual + K |delta|: with the estimation errors bounded
(projection), the error coordinates are ultimately bounded in a set that shrinks
with |delta|.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from symbolic import model
from symbolic.backend import CASADI
from symbolic.config import Config, VehicleParams
from symbolic.law import law_quantities
from symbolic.predictor import AppliedPeriod, PredictionBox, predict_state
from symbolic.sampling import random_inputs
from symbolic.signals import Signals

from .assumptions import Configuration
from .checks import Check, reduce_rho, timed
from .coords import Coords
from .lemmas import coordinate_rates, lyapunov_functions
from .rates import ErrorDynamics
from .setting import GENERIC_RATES, PROOF, ProofConfig

__all__ = [
    "Series",
    "TAYLOR",
    "DelayResult",
    "state_rate_coefficients",
    "predictor_order",
    "law_lipschitz",
    "run_delay",
]

CTRL_RATES = tuple(GENERIC_RATES[k] for k in ("tau_u", "tau_r", "F1_hat", "F2_hat", "F3_hat"))
#: Taylor order of the series arithmetic: coefficients h^0 .. h^ORDER.
ORDER = 5


# --- D1: the coefficients of V6_dot in the controller-state rates -------------------------------


def claimed_coefficients(pcfg: ProofConfig, c: Coords, s: Signals) -> tuple[Any, ...]:
    """dV6_dot/d(controller-state rate) in the proof's coordinates, where F3 (33) holds the closed-loop rd_dot."""
    g = pcfg.gains
    Ft = [F - Fh for F, Fh in zip(c.F, (s.F1_hat, s.F2_hat, s.F3_hat))]
    return (c.S1, c.S2, c.S1 - Ft[0] / g.gamma1, -Ft[1] / g.gamma2, c.S2 - Ft[2] / g.gamma3)


def state_rate_coefficients(
    pcfg: ProofConfig, c: Coords, s: Signals, ed: ErrorDynamics, conf: Configuration
) -> list[Check]:
    """D1: V6_dot (generic controller-state rates) is affine in them, with the coefficients claimed; F2_hat_dot's
    route through rd_dot, which the coordinates keep inside F3: dV6_dot/dF3 and drd/dF2_hat."""
    rates, _, _ = coordinate_rates(pcfg, c, s, ed, conf)
    V6 = lyapunov_functions(pcfg, c, s)["V6"]
    vd = sp.expand(PROOF.time_derivative(V6, rates))
    names = ("T1 (tau_u)", "T2 (tau_r)", "F1_hat_dot", "F2_hat_dot", "F3_hat_dot")
    out = []
    for rate, claim, name in zip(CTRL_RATES, claimed_coefficients(pcfg, c, s), names):
        coef, sec = timed(lambda rate=rate: sp.diff(vd, rate))
        res = reduce_rho(coef - claim)
        affine = all(sp.diff(coef, r2) == 0 for r2 in CTRL_RATES)
        out.append(
            Check(
                "D1",
                f"dV6_dot/d{name} = {claim}",
                f"coefficient of {name} in V6_dot",
                res == 0 and affine,
                res,
                True,
                sec,
                conf.name,
                "chain rule, exact",
            )
        )
    g, p = pcfg.gains, pcfg.vehicle
    claim = c.re + g.c2 * c.S2 - CTRL_RATES[4] / g.gamma3
    res = reduce_rho(sp.diff(vd, c.F3) - claim)
    out.append(
        Check(
            "D1",
            f"dV6_dot/dF3 = {claim}",
            "F3 enters through re_dot (33) and S2_dot (36)",
            res == 0,
            res,
            True,
            0.0,
            conf.name,
            "chain rule, exact",
        )
    )
    q = law_quantities(PROOF, pcfg, s)
    res = sp.simplify(sp.diff(q.rd, s.F2_hat) * p.m22 * q.rd_den_raw + 1)
    out.append(
        Check(
            "D1",
            "drd/dF2_hat = -1/(m22 vp cos psi_e) on the law (26)",
            "so F3 = ... - m33 rd_dot moves by m33 Delta F2_hat_dot/(m22 vp cos psi_e)",
            res == 0,
            res,
            True,
            0.0,
            "raw law, guards off",
            "exact",
        )
    )
    return out


# --- D2: the predictor's order, by Taylor-mode evaluation ------------------------------------------


class Series:
    """A power series in h truncated after h^ORDER (float coefficients): +, -, *, /, powers, comparisons.

    Order for comparisons: the lexicographic one of the coefficients, i.e. for every small h > 0.
    """

    __slots__ = ("c",)

    def __init__(self, c: Any):
        a = np.zeros(ORDER + 1)
        a[: min(len(np.atleast_1d(c)), ORDER + 1)] = np.atleast_1d(np.asarray(c, dtype=float))[: ORDER + 1]
        self.c = a

    @staticmethod
    def of(x: Any) -> "Series":
        return x if isinstance(x, Series) else Series([float(x)])

    def __add__(self, o: Any) -> "Series":
        return Series(self.c + Series.of(o).c)

    __radd__ = __add__

    def __neg__(self) -> "Series":
        return Series(-self.c)

    def __sub__(self, o: Any) -> "Series":
        return Series(self.c - Series.of(o).c)

    def __rsub__(self, o: Any) -> "Series":
        return Series(Series.of(o).c - self.c)

    def __mul__(self, o: Any) -> "Series":
        return Series(np.convolve(self.c, Series.of(o).c)[: ORDER + 1])

    __rmul__ = __mul__

    def reciprocal(self) -> "Series":
        a, out = self.c, np.zeros(ORDER + 1)
        out[0] = 1.0 / a[0]
        for k in range(1, ORDER + 1):
            out[k] = -sum(a[j] * out[k - j] for j in range(1, k + 1)) / a[0]
        return Series(out)

    def __truediv__(self, o: Any) -> "Series":
        return self * Series.of(o).reciprocal()

    def __rtruediv__(self, o: Any) -> "Series":
        return Series.of(o) * self.reciprocal()

    def __pow__(self, n: int) -> "Series":
        out = Series([1.0])
        for _ in range(n):
            out = out * self
        return out

    def _key(self) -> tuple[float, ...]:
        return tuple(self.c)

    def __lt__(self, o: Any) -> bool:
        return self._key() < Series.of(o)._key()

    def __gt__(self, o: Any) -> bool:
        return self._key() > Series.of(o)._key()

    def integral(self) -> "Series":
        """The series of its integral from 0 (coefficient k -> k+1, divided by k+1)."""
        return Series(np.concatenate([[0.0], self.c[:-1] / np.arange(1, ORDER + 1)]))


def _compose(f_taylor: Sequence[float], x: Series) -> Series:
    """f(x) for x = a + (x - a) from f's derivatives at a (f_taylor[k] = f^(k)(a)/k!)."""
    d = x - x.c[0]
    out, pw = Series([0.0]), Series([1.0])
    for coef in f_taylor:
        out, pw = out + coef * pw, pw * d
    return out


class _TaylorBackend:
    """The Backend protocol's numeric functions over :class:`Series` (what the predictor and model (1) use)."""

    name = "taylor"

    @staticmethod
    def sin(x: Any) -> Series:
        x = Series.of(x)
        a = x.c[0]
        return _compose([math.sin(a + k * math.pi / 2) / math.factorial(k) for k in range(ORDER + 1)], x)

    @staticmethod
    def cos(x: Any) -> Series:
        x = Series.of(x)
        a = x.c[0]
        return _compose([math.cos(a + k * math.pi / 2) / math.factorial(k) for k in range(ORDER + 1)], x)

    @staticmethod
    def abs(x: Any) -> Series:
        x = Series.of(x)
        return -x if x < 0 else x  # the sign at h = 0 holds over the period (no sign change inside it)

    @staticmethod
    def fmin(a: Any, b: Any) -> Series:
        return Series.of(a) if Series.of(a) < b else Series.of(b)

    @staticmethod
    def fmax(a: Any, b: Any) -> Series:
        return Series.of(a) if Series.of(a) > b else Series.of(b)


TAYLOR = _TaylorBackend()


def _flow_series(p: VehicleParams, X0: Sequence[float], tau: tuple[float, float]) -> list[Series]:
    """Taylor series in h of the exact flow of model (1) from X0 under tau held: Picard iteration, ORDER + 1 times."""
    X = [Series([x]) for x in X0]
    for _ in range(ORDER + 1):
        _, _, psi, u, v, r = X
        rate = model.kinematics(TAYLOR, psi, u, v, r) + model.dynamics(TAYLOR, p, u, v, r, tau[0], tau[1])
        X = [Series([x0]) + Series.of(d).integral() for x0, d in zip(X0, rate)]
    return X


@dataclass(frozen=True)
class OrderResult:
    """Over ``n`` random states: the largest difference of Taylor coefficient k (k = 0..ORDER), relative to its size."""

    n: int
    rel_diff: tuple[float, ...]  # per k, the max over states and components
    local_constant: float  # median |h^5 coefficient difference| in the position [m/s^5]: the local error h^5 C


def predictor_order(p: VehicleParams, n: int = 20, seed: int = 23) -> OrderResult:
    """D2: the one-period map of :func:`predict_state` against the exact flow of (1), coefficient by coefficient."""
    rng = np.random.default_rng(seed)
    h = Series([0.0, 1.0])
    box = PredictionBox(1e6, 1e6)  # no clamp acts: the orders are those of the scheme
    worst = np.zeros(ORDER + 1)
    c5 = []
    for _ in range(n):
        X0 = [
            0.0,
            0.0,
            rng.uniform(-3, 3),
            rng.uniform(0.2, 2) * rng.choice([-1, 1]),
            rng.uniform(0.05, 1) * rng.choice([-1, 1]),
            rng.uniform(0.05, 0.5) * rng.choice([-1, 1]),
        ]
        tau = (rng.uniform(-1000, 1000), rng.uniform(-300, 300))
        e, v = predict_state(
            TAYLOR,
            p,
            box,
            [Series([x]) for x in X0[:3]],
            [Series([x]) for x in X0[3:]],
            [AppliedPeriod(tau[0], tau[1], h)],
        )
        pred = [Series.of(a) for a in (*e, *v)]
        exact = _flow_series(p, X0, tau)
        for a, b in zip(pred, exact):
            scale = np.maximum(np.abs(b.c), 1e-300) + 1.0
            worst = np.maximum(worst, np.abs(a.c - b.c) / scale)
        c5.append(math.hypot(pred[0].c[5] - exact[0].c[5], pred[1].c[5] - exact[1].c[5]))
    return OrderResult(n, tuple(float(w) for w in worst), float(np.median(c5)))


# --- D3: the law's Lipschitz constants in the measured state ---------------------------------------


@dataclass(frozen=True)
class LipschitzResult:
    """Percentiles (50, 95, max) over ``n`` sampled states of |d f_j / d X| (2-norm over x, y, psi, u, v, r)."""

    n: int
    rows: dict[str, tuple[float, float, float]]


def law_lipschitz(cfg: Config, n: int = 5000, seed: int = 20150622) -> LipschitzResult:
    """D3: Jacobians of the law's smooth rates (sgn switched to 0) and of S1, S2 w.r.t. the measured state."""
    s, vecs = Signals.casadi()
    q = law_quantities(CASADI, cfg.with_options(guards=False), s)
    # AD differentiates sgn to 0, so the Jacobians of T1, T2 are those of their smooth parts (a boundary
    # layer's finite slope is included)
    rows = {
        "T1 (smooth part)": q.T1,
        "T2 (smooth part)": q.T2,
        "F1_hat_dot": q.F1_hat_dot,
        "F2_hat_dot": q.F2_hat_dot,
        "F3_hat_dot": q.F3_hat_dot,
        "S1": q.S1,
        "S2": q.S2,
    }
    X = ca.vertcat(vecs["eta"], vecs["nu"])
    norms = [ca.norm_2(ca.jacobian(e, X)) for e in rows.values()]
    f = ca.Function("lip", [vecs["eta"], vecs["nu"], vecs["ctrl"], vecs["ref"]], [ca.vertcat(*norms)]).map(n)
    x = random_inputs(n, np.random.default_rng(seed))
    vals = np.asarray(f(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T))
    return LipschitzResult(
        n, {k: (float(np.median(v)), float(np.percentile(v, 95)), float(np.max(v))) for k, v in zip(rows, vals)}
    )


@dataclass
class DelayResult:
    checks: list[Check] = field(default_factory=list)
    order: OrderResult | None = None
    lipschitz: LipschitzResult | None = None

    @property
    def order_holds(self) -> bool:
        """Coefficients h^0..h^4 agree to 1e-10 relative (double rounding of a few hundred operations), h^5 not."""
        return self.order is not None and max(self.order.rel_diff[:5]) < 1e-10 and self.order.rel_diff[5] > 1e-8


def run_delay(cfg: Config, pcfgs: dict[str, ProofConfig], c: Coords, s: Signals, ed: ErrorDynamics) -> DelayResult:
    """D1 on the `paper` law's chain (the coefficients do not depend on the adaptive laws), D2, D3."""
    res = DelayResult()
    res.checks = state_rate_coefficients(pcfgs["paper"], c, s, ed, Configuration("paper", True, True))
    res.order = predictor_order(cfg.vehicle)
    res.checks.append(
        Check(
            "D2",
            "the predictor's one-period map has the exact flow's Taylor coefficients through h^4",
            f"max relative difference h^0..h^4 {max(res.order.rel_diff[:5]):.1e}, h^5 {res.order.rel_diff[5]:.1e}",
            res.order_holds,
            0,
            True,
            0.0,
            "nominal model (1), no disturbance",
            "Taylor-mode, double",
        )
    )
    res.lipschitz = law_lipschitz(cfg)
    return res
