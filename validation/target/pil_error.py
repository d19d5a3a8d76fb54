"""How far the float32 controller on the target may be from the host's double build, and the check.

Error model, per row (input vector x: eta, nu, the controller state, ref, dt) and output k (ctrl_next):

* Rounding the inputs to float32 moves each x_j by at most u |x_j|
  (u = 2^-24), so to first order the output moves by at most
  u * sum_j |dy_k/dx_j| |x_j|; rounding the result adds u |y_k|. The
  float32 arithmetic adds roundings of intermediates of the same sizes
  (measured below). Hence the continuous part of the bound,

      |y32 - y64| <= MARGIN * u * (sum_j |J_kj x_j| + |y_k|),

  with J the exact Jacobian of the step (CasADi, from the same law). No
  column scale is needed: sum |J x| is the size of the terms that make up
  y_k, also where y_k crosses zero.
* The law switches on sign(S1) in T1 and sign(S2) in T2 (eqs. (21), (35)):
  where |S_i| is within its own float32 error band (the same formula
  applied to S_i), float32 and double may take opposite signs and tau_u
  (tau_r) may differ by the jump 2 ks_i dt; that is added to the bound
  of that output on those rows.

MARGIN = 4: on the 1,500 recorded closed-loop rows the measured error is
at most 0.87 of the first-order bound without margin (input rounding alone
up to 0.64, arithmetic alone up to 0.49); 4 keeps a factor > 4 of headroom and still
flags any error a few float32 ulp larger than the model allows (a double
constant or call left in the float32 code, a lost guard, a wrong libm).
The double build on the M4F (newlib's soft-float libm) is held to the same
rule with u = 2^-53.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from codegen.functions import controller_functions
from symbolic.config import Config
from symbolic.signals import DIAG, controller_state, history_state_names

from validation.host.api import STATUS, CompiledApi
from validation.host.compare import column_scaled_error

__all__ = [
    "U32",
    "U64",
    "MARGIN",
    "Sensitivity",
    "HostRun",
    "Comparison",
    "sensitivity",
    "host_api",
    "compare",
    "after_refusal",
    "error_row_problems",
]

U32 = 2.0**-24  # unit roundoff of float32
U64 = 2.0**-53  # unit roundoff of double
MARGIN = 4.0  # see the module docstring for why this size
CTRL_NAMES = ("tau_u", "tau_r", "F1_hat", "F2_hat", "F3_hat")  # the paper's law's state; any: controller_state(cfg)


@dataclass(frozen=True)
class Sensitivity:
    """Per row: double step output y, sum_j |dy/dx_j| |x_j|, switching functions S1, S2 and the same sum for them."""

    y: np.ndarray  # (n, n_ctrl)
    mag: np.ndarray  # (n, n_ctrl)
    s: np.ndarray  # (n, 2)
    mag_s: np.ndarray  # (n, 2)


def sensitivity(cfg: Config, rows: np.ndarray) -> Sensitivity:
    """Exact first-order sensitivities of ctrl_next and (S1, S2) to each input, from CasADi."""
    fns = {f.name(): f for f in controller_functions(cfg)}
    nc = len(controller_state(cfg))
    w = 13 + nc
    x = ca.SX.sym("x", w)
    args = (x[0:3], x[3:6], x[6 : 6 + nc], x[6 + nc : 12 + nc])
    ctrl_next, _ = fns["uuv_dsmc_step"](*args, x[12 + nc])
    diag = fns["uuv_dsmc_rhs"](*args)[1]
    s = ca.vertcat(diag[DIAG.index("S1")], diag[DIAG.index("S2")])
    f = ca.Function("sens", [x], [ctrl_next, ca.jacobian(ctrl_next, x), s, ca.jacobian(s, x)])
    rows = np.asarray(rows, dtype=float)
    n = len(rows)
    y, jac, sv, jac_s = (np.asarray(v) for v in f.map(n)(rows.T))
    absx = np.abs(rows)

    def weighted(j: np.ndarray, m: int) -> np.ndarray:  # (m, w n) blocks -> (n, m) of sum |J| |x|
        # An input that is exactly 0 is exact in both precisions and contributes nothing, also where the step
        # is not differentiable there (the forward supervisor's speed sqrt(u^2 + v^2) at rest: 0/0 in J).
        jx = np.abs(j.reshape(m, n, w)) * absx[None]
        return np.where(absx[None] == 0, 0.0, jx).sum(axis=2).T

    return Sensitivity(y.T, weighted(jac, nc), sv.T, weighted(jac_s, 2))


@dataclass(frozen=True)
class HostRun:
    """The double API on the host over rows: status, output tau, state.ctrl after."""

    status: np.ndarray
    tau: np.ndarray
    ctrl: np.ndarray


def host_api(api: CompiledApi, rows: np.ndarray) -> HostRun:
    """``ctl_step`` per row, state set as the harness sets it: ctrl from the row, tau_last = ctrl[0:2]."""
    st, tau, ctrl = [], [], []
    nc = len(controller_state(api.cfg))
    for r in np.asarray(rows, dtype=float):
        api.reset(r[6 : 6 + nc])
        api.state.tau_last[0], api.state.tau_last[1] = r[6], r[7]
        res = api.step(r[0:3], r[3:6], r[6 + nc : 12 + nc], float(r[12 + nc]))
        st.append(res.status)
        tau.append(res.tau)
        ctrl.append(api.ctrl)
    return HostRun(np.array(st, dtype=np.uint32), np.array(tau), np.array(ctrl))


@dataclass(frozen=True)
class Comparison:
    """Target results against the host double over the rows selected by ``mask``."""

    mask: np.ndarray  # (n,) rows compared
    err: np.ndarray  # (n, n_ctrl) |target - host|
    continuous: np.ndarray  # (n, n_ctrl) MARGIN u (sum |J x| + |y|)
    allowed: np.ndarray  # (n, n_ctrl) continuous + switching jumps
    switching: np.ndarray  # (n, 2) |S_i| inside its error band
    status_target: np.ndarray
    status_host: np.ndarray
    names: tuple[str, ...] = CTRL_NAMES  # of the state's entries, for the messages
    #: The columns holding tau_u, tau_r (the switching jump applies to them): ctrl_next[0:2] and, with a delay
    #: history, its newest period's copy of them.
    tau_cols: tuple[tuple[int, int], ...] = ((0, 1),)

    @property
    def ratio(self) -> np.ndarray:
        """err / (u (sum |J x| + |y|)), i.e. in units of the first-order bound without margin (0/0 -> 0)."""
        unit = self.continuous / MARGIN
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.err == 0, 0.0, self.err / unit)

    @property
    def flipped(self) -> np.ndarray:
        """(n, 2): switching rows where tau_u / tau_r did take the other sign of S
        (error beyond the continuous part)."""
        return self.switching & (self.err[:, :2] > self.continuous[:, :2])

    def off_band(self) -> np.ndarray:
        """(n, n_ctrl): entries not on a switching row of the tau they hold (the continuous model applies)."""
        keep = np.ones_like(self.err, dtype=bool)
        for cols in self.tau_cols:
            keep[:, list(cols)] = ~self.switching
        return keep

    def problems(self, what: str) -> list[str]:
        out = []
        bad = self.mask[:, None] & ~(self.err <= self.allowed)
        for i, k in zip(*np.nonzero(bad)):
            out.append(
                f"{what}: row {i} {self.names[k]} off by {self.err[i, k]:.3e} > allowed {self.allowed[i, k]:.3e}"
            )
        for i in np.nonzero(self.mask & (self.status_target != self.status_host))[0]:
            out.append(
                f"{what}: row {i} status {self.status_target[i]:#x} on the target, {self.status_host[i]:#x} on the host"
            )
        return out

    def column_scale_error(self, host_ctrl: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Per output, max |target - host| / (|host| + RMS of the column) over the compared, non-switching rows
        (the metric of tests/tolerance.py)."""
        sel = self.mask if rows is None else rows
        y = host_ctrl[sel]
        keep = self.off_band()[sel]
        # err is |target - host| already: compare it against 0 with host's column scale.
        rel = np.where(keep, column_scaled_error(y + self.err[sel], y), 0.0)
        return rel.max(axis=0)


def compare(
    target_ctrl: np.ndarray,
    target_status: np.ndarray,
    host: HostRun,
    sens: Sensitivity,
    rows: np.ndarray,
    mask: np.ndarray,
    u: float,
    cfg: Config,
) -> Comparison:
    """The error model's check of ``target_ctrl`` (state.ctrl after ctl_step, or raw ctrl_next) against ``host``."""
    y = host.ctrl
    err = np.abs(np.asarray(target_ctrl, dtype=float) - y)
    # below the normal range a result rounds to the precision's subnormal grid: absolute, not relative to |y|
    tiny = float(np.finfo(np.float32 if u == U32 else np.float64).smallest_subnormal)
    with np.errstate(invalid="ignore"):
        continuous = MARGIN * (u * (sens.mag + np.abs(y)) + tiny)
        switching = np.abs(sens.s) <= MARGIN * u * (sens.mag_s + np.abs(sens.s))
    switching &= mask[:, None]
    dt = np.asarray(rows, dtype=float)[:, -1]
    jumps = np.column_stack([2 * cfg.gains.ks1 * dt, 2 * cfg.gains.ks2 * dt])
    allowed = continuous.copy()
    names, hist = controller_state(cfg), history_state_names(cfg)
    cols = ((0, 1),) + (((names.index(hist[-3]), names.index(hist[-2])),) if hist else ())
    for c in cols:
        allowed[:, list(c)] += np.where(switching, jumps, 0.0)
    return Comparison(
        mask, err, continuous, allowed, switching, np.asarray(target_status, dtype=np.uint32), host.status, names, cols
    )


def after_refusal(cfg: Config, ctrl: np.ndarray, tau_last: np.ndarray, dt: float, dtype) -> np.ndarray:
    """The state a refused step leaves (the API header's contract): unchanged, but with a delay history the
    period (tau_last, dt) recorded as its newest when dt is valid in the precision ``dtype``."""
    out = np.array(ctrl, dtype=dtype, copy=True)
    names, hist = controller_state(cfg), history_state_names(cfg)
    d = dtype(dt)
    if hist and d == d and dtype(0) < d <= dtype(cfg.options.dt_max):
        first, n = names.index(hist[0]), len(hist)
        out[first : first + n - 3] = out[first + 3 : first + n].copy()
        out[first + n - 3 : first + n] = (dtype(tau_last[0]), dtype(tau_last[1]), d)
    return out


def error_row_problems(
    what: str,
    status: np.ndarray,
    tau: np.ndarray,
    ctrl: np.ndarray,
    rows: np.ndarray,
    mask: np.ndarray,
    dtype,
    cfg: Config | None = None,
) -> list[str]:
    """Rows with a non-finite input or dt out of range: ERR_INPUT, tau = last valid, state untouched (bit for bit,
    but for the delay history's record of the period: :func:`after_refusal`)."""
    cfg = cfg or Config()
    out = []
    expect = np.asarray(rows, dtype=dtype)
    nc = expect.shape[1] - 13
    for i in np.nonzero(mask)[0]:
        if status[i] != STATUS["ERR_INPUT"]:
            out.append(f"{what}: row {i} status {status[i]:#x}, expected ERR_INPUT")
        if not np.array_equal(np.asarray(tau[i], dtype=dtype), expect[i, 6:8]):
            out.append(f"{what}: row {i} output {tau[i]} is not the last valid tau {expect[i, 6:8]}")
        before = expect[i, 6 : 6 + nc]
        if not np.array_equal(
            np.asarray(ctrl[i], dtype=dtype), after_refusal(cfg, before, expect[i, 6:8], expect[i, -1], dtype)
        ):
            out.append(f"{what}: row {i} state.ctrl changed on a refused step (beyond the history's record)")
    return out
