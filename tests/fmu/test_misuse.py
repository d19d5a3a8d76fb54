"""Bad use of the FMU is refused, logged and recoverable, never a crash: step sizes, non-finite inputs,
calls out of the FMI 2.0 state machine's order, foreign value references and states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from validation.fmu.slave import FMI_ERROR, FMI_OK, FMI_WARNING, FmuController
from validation.host.api import ERROR_MASK, STATUS, CompiledApi, compile_api
from validation.sim.simulate import run_c

pytestmark = pytest.mark.fmu

DT = 0.01


@pytest.fixture(scope="module")
def traj(circle, circle_loop):
    """Plant states and references of the circle's first 2 s, as inputs to feed."""
    return run_c(circle.with_(duration=2.0), circle_loop)


@pytest.fixture(scope="module")
def api_library(tmp_path_factory):
    """The C API (generated/uuv_dsmc_api.c) compiled for ctypes: what the FMU must agree with."""
    return compile_api(build_dir=tmp_path_factory.mktemp("fmu_api"))


def _errors(ctl: FmuController) -> list[str]:
    return [r.message for r in ctl.log if r.status == FMI_ERROR]


def _refused(ctl: FmuController, call, *args) -> str:
    """``call(*args)`` returns fmi2Error / fmi3Error (fmpy raises), with a logged message; that message."""
    n = len(_errors(ctl))
    with pytest.raises(FMICallException) as exc:
        call(*args)
    assert exc.value.status == FMI_ERROR
    msgs = _errors(ctl)[n:]
    assert msgs, "the refusal must be logged"
    return msgs[-1]


@pytest.mark.parametrize("h", [0.0, -DT, 1.0000001, 2.0, math.inf, math.nan])
def test_step_size_outside_0_dt_max_is_refused(ctl, traj, h):
    ctl.initialize()
    ctl.set_inputs(traj.X[0], traj.ref[0])
    msg = _refused(ctl, ctl.do_step, 0.0, h)
    assert "communicationStepSize" in msg and "DT_MAX" in msg
    assert ctl.integer("state.steps") == [0] and ctl.tau() == [0.0, 0.0]  # nothing was stepped
    # The instance is in the error state (FMI 2.0 sec. 2.1.3) ...
    _refused(ctl, ctl.do_step, 0.0, DT)
    # ... and Reset brings it back.
    ctl.reset()
    ctl.initialize()
    ctl.set_inputs(traj.X[0], traj.ref[0])
    assert ctl.do_step(0.0, DT) == FMI_OK and ctl.integer("state.steps") == [1]


def test_dt_max_itself_is_accepted(ctl, traj, cfg):
    ctl.initialize()
    ctl.set_inputs(traj.X[0], traj.ref[0])
    assert ctl.do_step(0.0, cfg.options.dt_max) == FMI_OK


# (input index, bad value): NaN and +-Inf in several inputs, and finite values outside the C API's
# domain (codegen/domain.py): |x| > POS_MAX, |x - xd| > POS_ERR_MAX, |psi| > PSI_MAX, |u| > VEL_MAX,
# |r| > YAW_RATE_MAX, |yd_ddot| > ACC_MAX.
BAD_INPUTS = [(i, b) for b in (math.nan, math.inf, -math.inf) for i in (0, 2, 5, 6, 11)] + [
    (0, 1.5e7),
    (0, 2.0e5),
    (2, 2.0e4),
    (3, 150.0),
    (5, -10.5),
    (11, 101.0),
]


@pytest.mark.parametrize("which, bad", BAD_INPUTS)
def test_inputs_outside_the_domain_give_the_c_apis_status_and_held_tau(ctl, traj, api_library, which, bad):
    api = CompiledApi(api_library)
    ctl.initialize()
    for k in range(12):
        inputs = np.concatenate([traj.X[k], traj.ref[k]])
        if k in (5, 6):
            inputs[which] = bad
        ctl.set_inputs(inputs[:6], inputs[6:])
        fmi_status = ctl.do_step(k * DT, DT)
        c = api.step(inputs[:3], inputs[3:6], inputs[6:], DT)
        (status,) = ctl.integer("status")
        assert status == c.status, k
        assert np.array(ctl.tau()).tobytes() == c.tau.tobytes(), k  # bit for bit, held tau included
        if k in (5, 6):
            assert status & ERROR_MASK == STATUS["ERR_INPUT"] and fmi_status == FMI_WARNING
            assert any("ERR_INPUT" in r.message for r in ctl.log if r.status == FMI_WARNING)
        else:
            assert status & ERROR_MASK == 0 and fmi_status == FMI_OK
    assert ctl.integer("state.steps") == [10]  # the two refused steps are not counted


def test_calls_out_of_order_are_refused(fmu_path, traj):
    cases = {
        "doStep before initialization": lambda c: c.do_step(0.0, DT),
        "getReal while only instantiated": lambda c: c.real("tau_u"),
        "exitInitializationMode before enter": lambda c: c.slave.exitInitializationMode(),
        "terminate before initialization": lambda c: c.terminate(),
    }
    for what, call in cases.items():
        c = FmuController(fmu_path)
        try:
            msg = _refused(c, call, c)
            assert "not allowed in state 'instantiated'" in msg, what
        finally:
            c.close()
    c = FmuController(fmu_path)
    try:
        c.initialize()
        step_mode = "step complete" if c.fmi == "2" else "step mode"
        assert f"not allowed in state '{step_mode}'" in _refused(c, c.slave.enterInitializationMode)
    finally:
        c.close()
    c = FmuController(fmu_path)
    try:
        c.initialize()
        c.set_inputs(traj.X[0], traj.ref[0])
        c.do_step(0.0, DT)
        c.terminate()
        assert "not allowed in state 'terminated'" in _refused(c, c.do_step, DT, DT)
    finally:
        c.close()


def test_only_inputs_are_settable_and_references_must_exist(ctl):
    ctl.initialize()
    assert "not an input" in _refused(ctl, ctl.set_real, [ctl.vr["tau_u"]], [1.0])
    ctl.reset()
    ctl.initialize()
    missing = "does not exist" if ctl.fmi == "2" else "is not a variable of this type"
    assert missing in _refused(ctl, ctl.get_real, [10_000])
    ctl.reset()
    ctl.initialize()
    set_int = ctl.slave.setInteger if ctl.fmi == "2" else ctl.slave.setUInt32
    assert "no variable of this type" in _refused(ctl, set_int, [ctl.vr["status"]], [0])


def test_wrong_guid_is_not_instantiated(fmu_path, monkeypatch):
    from fmpy import fmi2, fmi3

    for cls in (fmi2.FMU2Slave, fmi3.FMU3Slave):
        real_init = cls.__init__

        def with_other_guid(self, _init=real_init, **kw):
            _init(self, **{**kw, "guid": "{00000000-0000-0000-0000-000000000000}"})

        monkeypatch.setattr(cls, "__init__", with_other_guid)
    with pytest.raises(Exception, match="Failed to instantiate"):
        FmuController(fmu_path)


def test_reset_restarts_from_ctl_init(ctl, traj):
    ctl.initialize()
    first = []
    for k in range(20):
        ctl.set_inputs(traj.X[k], traj.ref[k])
        ctl.do_step(k * DT, DT)
        first.append(ctl.tau())
    ctl.reset()
    ctl.initialize()
    assert ctl.tau() == [0.0, 0.0] and ctl.integer("state.steps") == [0]
    again = []
    for k in range(20):
        ctl.set_inputs(traj.X[k], traj.ref[k])
        ctl.do_step(k * DT, DT)
        again.append(ctl.tau())
    assert np.array(again).tobytes() == np.array(first).tobytes()


def test_foreign_serialized_state_is_refused(ctl, traj):
    ctl.initialize()
    blob = ctl.serialize(ctl.get_state())
    bad = bytes([blob[0] ^ 0xFF]) + blob[1:]
    assert "not a state of this FMU" in _refused(ctl, ctl.deserialize, bad)
    ctl.reset()
    assert "bytes" in _refused(ctl, ctl.deserialize, blob[:-8])


def test_logging_on_traces_the_calls(fmu_path, traj):
    c = FmuController(fmu_path, logging_on=True)
    try:
        c.initialize()
        c.set_inputs(traj.X[0], traj.ref[0])
        c.do_step(0.0, DT)
        calls = [r.message for r in c.log if r.category == "logCalls"]
        if c.fmi == "2":
            expected = [
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode",
                "fmi2SetReal",
                "fmi2DoStep",
            ]
        else:
            expected = ["fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3SetFloat64", "fmi3DoStep"]
        assert calls[: len(expected)] == expected
        c.slave.setDebugLogging(False, [])
        n = len(c.log)
        c.do_step(DT, DT)
        assert len(c.log) == n
        with pytest.raises(FMICallException):
            c.slave.setDebugLogging(True, ["noSuchCategory"])
        assert "unknown log category 'noSuchCategory'" in c.log[-1].message
    finally:
        c.close()


def test_fmi3_event_mode_is_refused_at_instantiation(fmu3_path):
    """hasEventMode=false: an importer asking for event mode gets no instance, and a logged reason."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(fmu3_path))
    slave = FMU3Slave(
        guid=md.guid, unzipDirectory=extract(str(fmu3_path)), modelIdentifier="uuv_dsmc", instanceName="ctl"
    )
    messages = []
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate(eventModeUsed=True, logMessage=lambda _e, _s, _c, msg: messages.append(msg.decode()))
    assert any("hasEventMode=false" in m for m in messages)
    slave.freeLibrary()
