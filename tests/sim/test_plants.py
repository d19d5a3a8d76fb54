"""External plants in the campaign's C loop (validation.sim.plants): the Python protocol, the plant FMU, the test
vehicle, the ocean current of the built-in plant."""

from __future__ import annotations

import dataclasses
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from symbolic.config import VehicleParams
from validation.campaign.engine import simulate
from validation.campaign.spec import load_spec
from validation.sim.plant import MATH, PlantSpec, param_plant_step_function, plant_parameters, plant_step
from validation.sim.plants.protocol import PlantError
from validation.sim.plants.ref import BUILTIN, applied_draws, parse_plant
from validation.sim.vehicles.build import build_twin_fmu
from validation.sim.vehicles.twin import TwinParams

pytestmark = pytest.mark.closedloop

TINY = "tests.sim.tiny_plant"
TWIN = "validation.sim.vehicles.twin_plant:TwinPlant"


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory, monkeypatch_module):
    monkeypatch_module.setenv("UUV_DSMC_CACHE", str(tmp_path_factory.mktemp("plant_cache")))


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def _runs(n: int, **change):
    """The default spec's first ``n`` draws, shortened to 60 s (600-6,000 periods: every factor still drawn)."""
    spec = load_spec(None)
    return [dataclasses.replace(spec.draw(i, 2015), duration=60.0, **change) for i in range(n)]


# --- the protocol ---------------------------------------------------------------------------------------------------


def test_a_python_plant_of_model_1_runs_the_built_in_plants_runs_exactly():
    """Model (1) written against the protocol (tests/sim/tiny_plant.py) on the built-in plant's draws, without (45)
    and without lag: the same trajectory bit for bit. The loop's noise, delay, the controller in both precisions and
    the coefficient factors (the tiny plant exposes the eleven coefficients) reach it exactly as the built-in plant;
    the C plant and the Python one do the same IEEE operations (the loop is built with -ffp-contract=off)."""
    ref = parse_plant(f"{TINY}:Paper")
    assert applied_draws(ref) == ", ".join(f"f_{n}" for n in (f.name for f in dataclasses.fields(VehicleParams)))
    runs = [r for r in _runs(12, disturbance_scale=0.0, lag=0.0)]
    assert {r.delay for r in runs} == {0, 1, 2} and {r.precision for r in runs} == {"double", "float32"}
    assert len({r.f_X_u for r in runs}) == len(runs) and all(r.noise_x > 0 for r in runs if r.noise_scale > 0)
    for r in runs:
        a, b = simulate(r), simulate(dataclasses.replace(r, plant=ref))
        assert np.array_equal(a.result.X, b.result.X) and np.array_equal(a.result.tau, b.result.tau), r.run_id
        assert _same(a.metrics, b.metrics), r.run_id


def _same(a: dict, b: dict) -> bool:
    """Equal metric rows, NaN (never reached) equal to NaN."""
    return a.keys() == b.keys() and all(x == y or (x != x and y != y) for x, y in ((a[k], b[k]) for k in a))


def test_the_lag_reaches_an_external_plant_as_its_mean_over_the_period():
    """With an actuator lag T the external plant receives, each period, the lag's exact mean over it,
    tau_cmd + (tau_a - tau_cmd) (1 - e^(-dt/T)) T/dt, with tau_a advancing by its closed form (a held-input step
    cannot see the lag vary inside the period; the built-in plant evaluates it at every RK4 stage). Checked against
    that formula on the commanded inputs the loop reports, to 1e-9 relative: the C loop's exp and NumPy's differ by
    an ulp, and the recursion over 600-6,000 periods adds a few more."""
    from tests.sim.tiny_plant import Recorder

    ref = parse_plant(f"{TINY}:Recorder")
    for r in [r for r in _runs(12) if r.lag > 0.05][:3]:
        sim = simulate(dataclasses.replace(r, plant=ref))
        got, cmd = np.array(Recorder.received), sim.result.tau
        decay = math.exp(-r.dt / r.lag)
        mean = (1 - decay) * r.lag / r.dt
        a, want = np.zeros(2), np.empty_like(cmd)
        for k, c in enumerate(cmd):
            want[k] = c + (a - c) * mean
            a = c + (a - c) * decay
        assert got.shape == cmd.shape
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(cmd))), r.run_id


def test_a_failing_python_plant_stops_the_run_with_its_own_error():
    with pytest.raises(
        RuntimeError, match=r"Python plant tests.sim.tiny_plant:Breaks: ValueError: thruster 2 overheated"
    ):
        simulate(dataclasses.replace(_runs(1)[0], plant=parse_plant(f"{TINY}:Breaks")))


@pytest.mark.parametrize(
    "arg,needle",
    [
        ("tests.sim.no_such_module:Paper", "cannot import tests.sim.no_such_module"),
        (f"{TINY}:Missing", "has no attribute Missing"),
        (f"{TINY}:NoStep", "has no step() method"),
        (f"{TINY}:BadStep", "must return eta = (x, y, psi) and nu = (u, v, r)"),
        ("Paper", "give module:factory"),
        ("missing.fmu", "no such file"),
    ],
)
def test_an_unusable_plant_is_one_line_naming_it(arg, needle):
    with pytest.raises(PlantError) as exc:
        parse_plant(arg)
    msg = str(exc.value)
    assert msg.startswith(f"--plant {arg}: ") and needle in msg and "\n" not in msg


# --- the test vehicle: Python plant and plant FMU ------------------------------------------------------------------


@pytest.fixture(scope="module")
def twin_fmus(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("twin_fmu")
    return {fmi: build_twin_fmu(out / fmi, fmi).path for fmi in ("2", "3")}


@pytest.mark.fmu
def test_the_test_vehicles_fmu_is_valid_for_fmpy(twin_fmus):
    from fmpy.validation import validate_fmu

    for fmi, path in twin_fmus.items():
        assert validate_fmu(str(path)) == [], fmi
        ref = parse_plant(str(path))
        names = {n for n, _ in ref.parameters}
        assert ref.kind == "fmu" and ref.thrust and {f.name for f in dataclasses.fields(TwinParams)} == names


@pytest.mark.fmu
def test_the_fmu_through_the_compiled_loop_is_the_python_plant(twin_fmus):
    """The plant FMU's doStep called from C (both FMI versions) against the Python plant evaluating the same CasADi
    functions through CasADi's own evaluator, on six drawn runs (noise, delay, lag, both precisions, the coefficient
    factors and a current). Tolerance 1e-9 m and rad: both compute the same expression graph in IEEE double without
    fused multiply-add, so they agree to a few ulps (measured: bit for bit); a few ulps grown by 60 s of closed loop
    stay far below 1e-9."""
    spec = load_spec("current.toml")
    runs = [dataclasses.replace(spec.draw(i, 2015), duration=60.0) for i in range(6)]
    assert any(r.lag > 0 for r in runs) and any(r.current_speed > 0.1 for r in runs)
    py = parse_plant(TWIN)
    for r in runs:
        a = simulate(dataclasses.replace(r, plant=py))
        for fmi, path in twin_fmus.items():
            b = simulate(dataclasses.replace(r, plant=parse_plant(str(path))))
            assert b.result.completed == a.result.completed == round(r.duration / r.dt)
            assert np.max(np.abs(a.result.X - b.result.X)) <= 1e-9, (r.run_id, fmi)
            assert np.max(np.abs(a.result.thrust - b.result.thrust)) <= 1e-6, (r.run_id, fmi)  # N: x 1e3 of a state's


@pytest.mark.fmu
def test_a_malformed_fmu_is_refused_naming_what_it_lacks(twin_fmus, tmp_path):
    src = twin_fmus["2"]
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'name="psi0"', b'name="psi_start"')
            zout.writestr(item, data)
    with pytest.raises(PlantError) as exc:
        parse_plant(str(bad))
    assert str(exc.value).startswith(f"--plant {bad}: lacks parameter psi0 (a plant FMU has inputs tau_u, tau_r")
    (tmp_path / "x.fmu").write_bytes(b"not a zip")
    with pytest.raises(PlantError, match="not an FMU"):
        parse_plant(str(tmp_path / "x.fmu"))


def test_the_test_vehicle_is_not_model_1():
    """What the vehicle has that model (1) has not: sway-yaw mass coupling, cross damping, asymmetric thrust."""
    from validation.sim.vehicles.twin import allocation, mass_matrix

    p = TwinParams()
    assert mass_matrix(p)[2] == pytest.approx(p.m * p.x_g - p.Y_rdot) and mass_matrix(p)[2] > 10
    assert p.Y_r != 0 and p.N_v != 0 and p.N_v != p.Y_r
    tp, ts = allocation(MATH, p, 1e4, 0.0)
    assert (tp, ts) == (p.thrust_ahead, p.thrust_ahead)
    tp, ts = allocation(MATH, p, -1e4, 0.0)
    assert (tp, ts) == (-p.thrust_astern, -p.thrust_astern) and p.thrust_astern < p.thrust_ahead
    tp, ts = allocation(MATH, p, 1e4, 20.0)  # surge saturated: the yaw moment asked for is kept
    assert p.arm * (tp - ts) == pytest.approx(20.0) and max(tp, ts) == p.thrust_ahead


# --- the ocean current of the built-in plant ------------------------------------------------------------------------


def test_a_vehicle_at_rest_in_the_water_drifts_with_the_current():
    """No input, no disturbance, the vehicle at rest relative to the water: it moves with the current, x = V_c t, and
    measures its ground velocity R(psi)^T V_c in the body frame. Exact to 1e-12 m after 1000 steps: the relative
    velocity stays exactly zero (no force acts), only the kinematics' sums round."""
    p = VehicleParams().scaled(1.1)
    vc = (0.3, -0.2)
    plant = PlantSpec(p, (0.0, 0.0, 0.0), vc)
    psi = 0.7
    u_g = math.cos(psi) * vc[0] + math.sin(psi) * vc[1]
    v_g = -math.sin(psi) * vc[0] + math.cos(psi) * vc[1]
    x = (1.0, 2.0, psi, u_g, v_g, 0.0)
    for k in range(1000):
        x = plant_step(MATH, plant, x, (0.0, 0.0), (0.0, 0.0, 0.0), 0.01 * k, 0.01)
    assert x[0] == pytest.approx(1.0 + 0.3 * 10.0, abs=1e-12) and x[1] == pytest.approx(2.0 - 0.2 * 10.0, abs=1e-12)
    assert x[2:] == pytest.approx((psi, u_g, v_g, 0.0), abs=1e-12)


def test_the_current_damps_the_motion_relative_to_the_water():
    """Held still over ground in a 0.3 m/s current, the vehicle is pushed along it: the damping acts on the relative
    velocity (-0.3 m/s), so the ground velocity grows toward the current's. The C plant (run-time parameters) and
    the Python plant agree to 1e-12 (same lines, rounding)."""
    p = VehicleParams()
    plant = PlantSpec(p, (0.0, 0.0, 0.0), (0.3, 0.0))
    x = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    y = plant_step(MATH, plant, x, (0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.1)
    assert y[3] > 0 and abs(y[4]) < 1e-15
    fn = param_plant_step_function()
    c = np.array(fn(x, [0.0, 0.0], [0.0, 0.0, 0.0], 0.0, 0.1, plant_parameters(plant))).ravel()
    assert c == pytest.approx(y, abs=1e-12)


def test_no_current_is_the_plant_without_current_bit_for_bit():
    """The default campaign draws still water: its runs (any drawn direction) are those of the plant before the
    current existed, whose C is the baked plant of validation.reproduce (tests/sim/test_campaign_loop.py checks the
    loop against it); here: the direction does not matter at zero speed, and a current changes the run."""
    r = _runs(1)[0]
    assert r.current_speed == 0.0 and BUILTIN == r.plant
    a = simulate(r)
    b = simulate(dataclasses.replace(r, current_direction=r.current_direction + 1.0))
    assert np.array_equal(a.result.X, b.result.X)
    c = simulate(dataclasses.replace(r, current_speed=0.3))
    assert not np.array_equal(a.result.X, c.result.X)


def test_reproduce_runs_the_scenarios_on_an_external_plant(tmp_path, capsys):
    """`python -m validation.reproduce --plant`: the campaign's loop on the plant as given. On model (1) written as a
    Python plant without (45) the C loop's trajectory differs from the built-in one only by the missing disturbance:
    with it the dubins path at dt 0.1 s from the paper's start is tracked to a few centimetres either way."""
    from validation.sim import reproduce

    out = tmp_path / "rep"
    assert (
        reproduce.main(
            ["--plant", f"{TINY}:Paper", "--scenario", "dubins", "--dt", "0.1", "--heading", "-0.3", "--out", str(out)]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "external plant tests.sim.tiny_plant:Paper" in printed and "CasADi" not in printed
    assert (out / "dubins.png").stat().st_size > 10_000
    md = (out / "metrics.md").read_text()
    assert "plant `tests.sim.tiny_plant:Paper`" in md and "no cross-check" in md
    e_rms = float(next(line for line in md.splitlines() if line.startswith("| dubins")).split("|")[3])
    assert e_rms < 0.1


def test_docs_list_every_constant_of_the_test_vehicle_as_it_is():
    """docs/plants.md's table of the test vehicle's constants is the code's (name, value, unit)."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "plants.md").read_text()
    for f in dataclasses.fields(TwinParams):
        row = f"| `{f.name}` | {getattr(TwinParams(), f.name):g} | {f.metadata['unit']} | "
        assert row in text, row
