"""The options' C (forward = true, delay_steps = 2, both) against their CasADi Functions, and through the real C API.

Each configuration is exported into a temporary folder (never generated/) and
compiled with the host compiler: the raw functions (SIL, double), both
precisions' API. Issue 22's cases (each mode and each switch, starts facing
exactly away, exactly on the reference, exactly at |psi_e| = pi/2) and issue
23's (the ring's first N steps, each period's own dt, an error step's record,
the prediction) are checked through ``ctl_step`` and the campaign's C loop.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from codegen.export import export
from codegen.functions import PREDICTION_BOX, controller_functions, rhs_outputs
from codegen.precision import DOUBLE, FLOAT32, PRECISIONS
from symbolic.backend import NUMPY
from symbolic.config import DELAY_STEPS_MAX, Config
from symbolic.guards import status_flag_names
from symbolic.predictor import history_from_vector, predict_state
from symbolic.signals import CTRL, DIAG, ETA, NU, continuous_state, controller_state, history_state_names, state_box
from tests.tolerance import assert_close_columns
from validation.campaign.engine import simulate
from validation.campaign.spec import load_spec
from validation.host.api import ERROR_MASK, STATUS, CompiledApi, compile_api
from validation.host.sampling import random_inputs
from validation.host.sil import compile_generated
from validation.target.pil_error import U32, compare, host_api, sensitivity
from validation.target.pil_inputs import COMPARE, edge_inputs, recorded_inputs

pytestmark = pytest.mark.sil

FORWARD = Config().with_options(forward=True)
CONFIGS = {
    "forward": FORWARD,
    "delay2": Config().with_options(delay_steps=2),
    "both": Config().with_options(forward=True, delay_steps=2),
}
FP = FORWARD.forward
N = 1000


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """name -> (cfg, export folder, raw double functions, API library), built once per configuration asked for."""
    cache: dict[str, tuple] = {}

    def get(name: str, cfg: Config | None = None):
        if name not in cache:
            cfg = cfg or CONFIGS[name]
            d = tmp_path_factory.mktemp(name)
            export(cfg, d / "c")
            cache[name] = (
                cfg,
                d / "c",
                compile_generated(d / "c", d / "sil", cfg=cfg),
                compile_api(d / "c", d / "api"),
            )
        return cache[name]

    return get


def _inputs(cfg: Config, n: int, rng: np.random.Generator) -> tuple:
    """random_inputs with the configuration's state beyond ctrl's five drawn in its box (the mode 0 or 1; the
    history's tau within the limits, its dt in (0, 0.1] s)."""
    x = random_inputs(n, rng)
    box = state_box(cfg)[len(CTRL) :]
    names = controller_state(cfg)[len(CTRL) :]
    cols = []
    for name, (lo, hi) in zip(names, box):
        if name == "tracking":
            cols.append(rng.integers(0, 2, n).astype(float))
        elif name.endswith("_dt"):
            cols.append(rng.uniform(1e-3, 0.1, n))
        else:
            cols.append(rng.uniform(lo, hi, n) / 4)  # the integrals and the applied tau, well inside their box
    ctrl = np.column_stack([x.ctrl, *cols]) if cols else x.ctrl
    return x.eta, x.nu, ctrl, x.ref, x.dt


@pytest.mark.parametrize("name", list(CONFIGS))
def test_c_equals_casadi(built, name):
    # 1e-12, as tests/generated_c/test_sil.py states it: the C is CasADi's own instruction list compiled without
    # FMA contraction; what remains is libm against CasADi's calls to it and constant folding, a few ulp.
    cfg, _, raw, _ = built(name)
    fns = {f.name().removeprefix("uuv_dsmc_"): f for f in controller_functions(cfg)}
    eta, nu, ctrl, ref, dt = _inputs(cfg, N, np.random.default_rng(71))
    ref_rhs = [np.asarray(o).T for o in fns["rhs"].map(N)(eta.T, nu.T, ctrl.T, ref.T)]
    ref_step = [np.asarray(o).T for o in fns["step"].map(N)(eta.T, nu.T, ctrl.T, ref.T, dt.T)]
    got_rhs = [np.array(o) for o in zip(*[raw.rhs(eta[i], nu[i], ctrl[i], ref[i]) for i in range(N)])]
    got_step = [np.array(o) for o in zip(*[raw.step(eta[i], nu[i], ctrl[i], ref[i], dt[i]) for i in range(N)])]
    names = {"ctrl_dot": continuous_state(cfg), "diag": DIAG, "mode": ("mode",), "pred": ETA + NU}
    for out, a, b in zip(rhs_outputs(cfg), got_rhs, ref_rhs):
        assert_close_columns(a, b, 1e-12, names[out])
    assert_close_columns(got_step[0], ref_step[0], 1e-12, controller_state(cfg))
    assert np.array_equal(got_step[1], got_step[0][:, :2]), "tau must be the first two entries of ctrl_next"


@pytest.mark.parametrize("name", list(CONFIGS))
def test_double_api_is_the_step_status_function(built, name):
    # Bit-exact: ctl_step runs the step_status body on the positions with the reference point as origin
    # (x - xd, 0): the same numbers fed to the Function give the same bits, the status its flags.
    cfg, _, _, lib = built(name)
    api = CompiledApi(lib, DOUBLE, cfg)
    fn = {f.name(): f for f in controller_functions(cfg)}["uuv_dsmc_step_status"]
    eta, nu, ctrl, ref, dt = _inputs(cfg, 300, np.random.default_rng(3))
    flags = status_flag_names(cfg.options)
    for i in range(300):
        api.reset(ctrl[i])
        res = api.step(eta[i], nu[i], ref[i], float(dt[i, 0]))
        shifted = np.array([eta[i, 0] - ref[i, 0], eta[i, 1] - ref[i, 1], eta[i, 2]])
        r0 = np.array([0.0, 0.0, *ref[i, 2:]])
        nxt, tau, f = (np.asarray(o).ravel() for o in fn(shifted, nu[i], ctrl[i], r0, dt[i]))
        assert np.array_equal(api.ctrl, nxt) and np.array_equal(res.tau, tau)
        assert res.status == sum(STATUS[n.upper()] for n, v in zip(flags, f) if v != 0)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_float32_api_within_the_pil_error_model(built, name):
    # The float32 API on the host against the double one on the configuration's recorded closed-loop rows and
    # edge rows: the PIL's error model (validation/target/pil_error.py, MARGIN 4 u and the 2 ks dt switching
    # jump), the tolerance the M4F is held to; status bits equal.
    cfg, _, _, lib = built(name)
    rec = recorded_inputs(cfg).rows()[::5]
    edge, kinds = edge_inputs(cfg)
    keep = np.array(kinds) == COMPARE
    rows = np.vstack([rec, edge.rows()[keep]])
    f32, f64 = CompiledApi(lib, FLOAT32, cfg), CompiledApi(lib, DOUBLE, cfg)
    target, host = host_api(f32, rows.astype(np.float32).astype(float)), host_api(f64, rows)
    cmp = compare(target.ctrl, target.status, host, sensitivity(cfg, rows), rows, np.ones(len(rows), bool), U32, cfg)
    assert not cmp.problems("float32 API vs double"), cmp.problems("float32 API vs double")[:5]


# --- issue 22 through the C API ------------------------------------------------------------------------------

LINE_REF = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]  # the reference point at the origin heading +x at 1 m/s
I_MODE = controller_state(FORWARD).index("tracking")


def _forward_step(api: CompiledApi, pose, nu, tracking: float, dt: float = 0.05):
    state = np.zeros(len(controller_state(FORWARD)))
    state[I_MODE] = tracking
    api.reset(state)
    res = api.step(pose, nu, LINE_REF, dt)
    assert not res.status & ERROR_MASK
    return api.ctrl[I_MODE], bool(res.status & STATUS["APPROACH"])


# Each condition of the handover violated alone, by a margin well above rounding (1e-3 of its scale).
OUTSIDE = {
    "heading": ((0.0, 0.0, FP.psi_on + 1e-3), (1.0, 0.0, 0.0)),
    "distance": ((-(FP.e_on + 1e-3), 0.0, 0.0), (1.0, 0.0, 0.0)),
    "lead": ((FP.lead_on + 1e-3, 0.0, 0.0), (1.0, 0.0, 0.0)),
    "speed": ((0.0, 0.0, 0.0), (1.0 - FP.speed_on - 1e-3, 0.0, 0.0)),
}


@pytest.mark.parametrize("p", PRECISIONS, ids=lambda p: p.name)
def test_each_mode_and_each_switch_through_ctl_step(built, p):
    cfg, _, _, lib = built("forward")
    api = CompiledApi(lib, p, cfg)
    # approach -> track inside the region: on the reference, along its course, at its speed
    assert _forward_step(api, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.0) == (1.0, False)
    for why, (pose, nu) in OUTSIDE.items():  # approach stays outside each predicate
        assert _forward_step(api, pose, nu, 0.0) == (0.0, True), why
    # track holds in the hysteresis band (beyond the handover's heading and distance, inside psi_off, e_off)
    band = (-(FP.e_on + FP.e_off) / 2, 0.0, (FP.psi_on + FP.psi_off) / 2)
    assert _forward_step(api, band, (1.0, 0.0, 0.0), 1.0) == (1.0, False)
    assert _forward_step(api, band, (1.0, 0.0, 0.0), 0.0) == (0.0, True)
    # track -> approach beyond psi_off, and beyond e_off
    assert _forward_step(api, (0.0, 0.0, FP.psi_off + 1e-3), (1.0, 0.0, 0.0), 1.0) == (0.0, True)
    assert _forward_step(api, (-(FP.e_off + 1e-3), 0.0, 0.0), (1.0, 0.0, 0.0), 1.0) == (0.0, True)
    # at |psi_e| = pi/2 the paper's law's divisor vanishes: the supervisor is in approach, no SINGULAR_GUARD
    for psi in (math.pi / 2, -math.pi / 2):
        state = np.zeros(len(controller_state(cfg)))
        state[I_MODE] = 1.0
        api.reset(state)
        res = api.step((0.0, 0.0, psi), (1.0, 0.0, 0.0), LINE_REF, 0.05)
        assert res.status & STATUS["APPROACH"] and not res.status & (STATUS["SINGULAR_GUARD"] | ERROR_MASK)


SPEC = load_spec(None)


@pytest.fixture(scope="module")
def loop_cache(tmp_path_factory):
    """One build folder for the campaign loops of this module (each configuration's loop is built once)."""
    return tmp_path_factory.mktemp("loops")


def _calm_run(heading: float, along: float, cross: float, controller: Config, precision: str = "double"):
    """A run of the default campaign made calm: circle, nominal plant and no disturbance, noise, delay or lag,
    dt = 0.05 s, 300 s; the start as given."""
    run = SPEC.draw(0, SPEC.seed)
    plant = {
        f"f_{n}": 1.0 for n in ("m", "Iz", "X_udot", "Y_vdot", "N_rdot", "X_u", "X_uu", "Y_v", "Y_vv", "N_r", "N_rr")
    }
    noise = {f"noise_{s}": 0.0 for s in ("x", "y", "psi", "u", "v", "r")}
    return dataclasses.replace(
        run,
        scenario="circle",
        precision=precision,
        dt=0.05,
        duration=300.0,
        disturbance_scale=0.0,
        noise_scale=0.0,
        delay=0,
        lag=0.0,
        along=along,
        cross=cross,
        heading=heading,
        **plant,
        **noise,
        controller=controller,
    )


@pytest.mark.parametrize("precision", ["double", "float32"])
@pytest.mark.parametrize(
    "start", ["facing exactly away", "exactly on the reference", "at |psi_e| = +pi/2", "at |psi_e| = -pi/2"]
)
def test_hard_starts_end_bow_first_through_the_c_loop(start, precision, loop_cache):
    # The campaign's C loop over the exported forward C API (the status bits step by step). Facing exactly away
    # is the paper law's reversed equilibrium: the supervisor approaches first and hands over once.
    heading, along, cross = {
        "facing exactly away": (math.pi, -5.0, 0.0),
        "exactly on the reference": (0.0, 0.0, 0.0),
        "at |psi_e| = +pi/2": (math.pi / 2, 0.0, 0.0),
        "at |psi_e| = -pi/2": (-math.pi / 2, 0.0, 0.0),
    }[start]
    sim = simulate(_calm_run(heading, along, cross, FORWARD, precision), cache_dir=loop_cache)
    m = sim.metrics
    approach = (sim.result.status & STATUS["APPROACH"]) != 0
    assert m["finite"] and m["converged"] and not m["reversed"], m
    assert approach[0] and not approach[-1] and 1 <= m["mode_switches"] <= 2, m["mode_switches"]
    assert m["t_handover"] == pytest.approx(0.05 * int(np.argmin(approach)), abs=1e-9)
    assert m["n_approach"] == int(approach.sum())
    # the paper's law from the start facing exactly away sits on its reversed equilibrium
    if start == "facing exactly away":
        paper = simulate(_calm_run(heading, along, cross, Config(), precision), cache_dir=loop_cache).metrics
        assert paper["reversed"] and paper["mode_switches"] == 0 and math.isnan(paper["t_handover"])


# --- issue 23 through the C API ------------------------------------------------------------------------------


def _delay_cfg(n: int) -> Config:
    return Config().with_options(delay_steps=n)


@pytest.mark.parametrize("n", [1, 2, DELAY_STEPS_MAX])
def test_the_ring_fills_from_init_with_each_periods_own_dt(built, n):
    # After ctl_init every period is (0, 0, 0); step k appends (tau it returned, dt it was given), so after k < N
    # steps the oldest N - k periods are still zero (the first N steps after init), and the ring holds each
    # period's own dt, newest last, bit for bit.
    cfg, _, _, lib = built(f"delay{n}", _delay_cfg(n))
    first = controller_state(cfg).index(history_state_names(cfg)[0])
    for p in PRECISIONS:
        api = CompiledApi(lib, p, cfg)
        real = np.float32 if p == FLOAT32 else np.float64
        applied = []
        for k in range(n + 2):
            dt = 0.02 + 0.01 * k  # a dt that changes between calls
            res = api.step([1.0 - 0.1 * k, 2.0, 0.3], [1.0, 0.1, 0.05], [0.1 * k, 0.0, 1.0, 0.2, 0.01, 0.02], dt)
            assert not res.status & ERROR_MASK
            applied.append((res.tau[0], res.tau[1], real(dt)))
            hist = np.array(api.ctrl[first:]).reshape(n, 3)
            want = np.zeros((n, 3))
            recent = np.array(applied[-n:], dtype=float)
            want[n - len(recent) :] = recent
            assert np.array_equal(hist, want), (p.name, k)


def test_an_error_step_records_the_period_and_nothing_else(built):
    # The API header's contract with a history: ERR_INPUT with st and dt valid records (tau_last, dt) as the newest
    # period and leaves everything else as it was; an invalid dt (or no state) records nothing.
    cfg, _, _, lib = built("delay2")
    first = controller_state(cfg).index(history_state_names(cfg)[0])
    good = ([1.0, 2.0, 0.3], [1.0, 0.1, 0.05], [0.0, 0.0, 1.0, 0.2, 0.01, 0.02])
    for p in PRECISIONS:
        api = CompiledApi(lib, p, cfg)
        for k in range(3):
            api.step(*good, 0.01 + 0.01 * k)
        before = api.ctrl.copy()
        tau_last = np.array(api.state.tau_last[:])
        res = api.step([math.nan, 2.0, 0.3], good[1], good[2], 0.07)
        assert res.status == STATUS["ERR_INPUT"] and np.array_equal(res.tau, tau_last)
        after = api.ctrl
        assert np.array_equal(after[:first], before[:first]), "only the history may change on an error step"
        assert np.array_equal(after[first : first + 3], before[first + 3 :])
        assert np.array_equal(after[first + 3 :], [*tau_last, np.float32(0.07) if p == FLOAT32 else 0.07])
        for bad_dt in (0.0, -0.01, math.nan, 1.5):
            res = api.step([math.nan, 2.0, 0.3], good[1], good[2], bad_dt)
            assert res.status == STATUS["ERR_INPUT"] and res.state_after == res.state_before
        res = api.step(*good, 0.01, null="state")
        assert res.status == STATUS["ERR_INPUT"] and res.state_after == res.state_before


@pytest.mark.parametrize("n", [1, 2, DELAY_STEPS_MAX])
def test_the_c_prediction_is_the_predictor(built, n):
    # The rhs's pred output (what the law runs on) against symbolic.predictor.predict_state evaluated in NumPy on
    # the same inputs: one formula, two evaluation orders. 1e-12 (column-scaled, as the SIL's), with positions
    # moved by up to tens of metres and speeds of a few m/s.
    cfg, _, raw, _ = built(f"delay{n}", _delay_cfg(n))
    eta, nu, ctrl, ref, _ = _inputs(cfg, 500, np.random.default_rng(n))
    got = np.array([raw.rhs(eta[i], nu[i], ctrl[i], ref[i])[2] for i in range(500)])
    hist = history_from_vector(list(ctrl[:, len(CTRL) :].T), n)
    e, v = predict_state(NUMPY, cfg.vehicle, PREDICTION_BOX, tuple(eta.T), tuple(nu.T), hist)
    assert_close_columns(got, np.column_stack([*e, *v]), 1e-12, ETA + NU)
    assert not np.allclose(got[:, :2], eta[:, :2]), "a history of periods must move the prediction"


def test_delay_zero_is_the_default_export(built, tmp_path):
    # N = 0: the default controller, the committed C byte for byte (tests/codegen checks generated/ itself)
    from codegen.paths import GENERATED

    export(_delay_cfg(0), tmp_path / "c")
    for name in ("uuv_dsmc.c", "uuv_dsmc_api.h", "uuv_dsmc_f32_api.c", "uuv_dsmc_status.h"):
        assert (tmp_path / "c" / name).read_bytes() == (GENERATED / name).read_bytes(), name
