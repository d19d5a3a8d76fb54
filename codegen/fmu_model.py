"""The FMU's variables and units: one table, rendered into modelDescription.xml and the wrapper's C.

Value references are numbered per type in table order, so the XML and the C
(``#define VR_*``, the start-value tables) are written from the same list and
cannot disagree. Inputs come first (Real 0..11: measurement, then reference),
as the wrapper's only settable variables.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from . import status
from symbolic.config import Config
from symbolic.signals import DIAG, state_entries

from .domain import DOMAIN

__all__ = [
    "UNITS",
    "Var",
    "MEASUREMENT",
    "REFERENCE",
    "model_variables",
    "config_unit",
    "config_constants",
]

#: FMI unit name -> exponents of the SI base units (FMI 2.0 section 2.2.2, BaseUnit attributes).
UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "rad/s3": {"rad": 1, "s": -3},
    "1/s": {"s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3},
    "N.m/s": {"kg": 1, "m": 2, "s": -3},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "kg/s": {"kg": 1, "s": -1},
    "kg/m": {"kg": 1, "m": -1},
    "kg.m2/s": {"kg": 1, "m": 2, "s": -1},
    "kg.m": {"kg": 1, "m": 1},
    "kg.m/s": {"kg": 1, "m": 1, "s": -1},
    "kg/s2": {"kg": 1, "s": -2},
    "kg.m2/s2": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "1/s2": {"s": -2},
}

# symbolic/config.py's unit strings -> FMI unit names ("same as S": phi has the unit of S1 or S2, so none).
_CONFIG_UNITS = {
    "kg": "kg",
    "kg m^2": "kg.m2",
    "kg/s": "kg/s",
    "kg/m": "kg/m",
    "kg m^2/s": "kg.m2/s",
    "1/s": "1/s",
    "N/s": "N/s",
    "N m/s": "N.m/s",
    "kg/s^2": "kg/s2",
    "kg m^2/s^2": "kg.m2/s2",
    "m/s": "m/s",
    "N": "N",
    "N m": "N.m",
    "s": "s",
    "1": "1",
    "same as S": None,
    "N/m": "N/m",
    "N m/rad": "N.m/rad",
    "rad": "rad",
    "m": "m",
    "rad/s": "rad/s",
    "1/s^2": "1/s2",
}


@dataclass(frozen=True)
class Var:
    """One FMI scalar variable (FMI 2.0 section 2.2.7)."""

    name: str
    type: str  # Real, Integer, Boolean, String
    causality: str  # input, output, local
    variability: str  # continuous, discrete, constant
    description: str
    start: Any
    unit: str | None = None
    macro: str | None = None  # VR_<macro> in the wrapper; None: reached through a table only
    bound: float | None = None  # |value| <= bound: the C API's input domain (min = -bound, max = bound)
    init: str | None = None  # 'initial' where it is not the default below (a plant's outputs: 'calculated')

    @property
    def initial(self) -> str | None:
        """FMI 'initial': ``init`` if given; else none for inputs (start is required, initial not allowed),
        'exact' otherwise. A 'calculated' variable has no start attribute (the FMU computes it)."""
        if self.init is not None:
            return self.init
        return None if self.causality == "input" else "exact"


#: (name, unit, description) of the measurement inputs, in uuv_dsmc_measurement's order.
MEASUREMENT = (
    ("x", "m", "measured earth-frame x (north) position"),
    ("y", "m", "measured earth-frame y (east) position"),
    ("psi", "rad", "measured yaw, any finite value (not wrapped)"),
    ("u", "m/s", "measured surge velocity"),
    ("v", "m/s", "measured sway velocity"),
    ("r", "rad/s", "measured yaw rate"),
)
#: the reference inputs, in uuv_dsmc_reference's order.
REFERENCE = (
    ("xd", "m", "reference x position"),
    ("yd", "m", "reference y position"),
    ("xd_dot", "m/s", "reference x velocity (analytic derivative)"),
    ("yd_dot", "m/s", "reference y velocity; speed |(xd_dot, yd_dot)| should stay >= vp_min"),
    ("xd_ddot", "m/s2", "reference x acceleration"),
    ("yd_ddot", "m/s2", "reference y acceleration"),
)
# Units and meaning of the law's diagnostics (symbolic.signals.DIAG order), nominal SI units of the paper's symbols.
_DIAG = {
    "xe": ("m", "body-frame along-track error, eq. (6)"),
    "ye": ("m", "body-frame cross-track error, eq. (6)"),
    "psi_e": ("rad", "course error psi - psi_d, eq. (6)"),
    "ue": ("m/s", "surge velocity error u - ud, eq. (10)"),
    "alpha_ve": ("m/s", "virtual velocity error alpha_v - alpha_vd, eq. (10)"),
    "re": ("rad/s", "yaw rate error r - rd, eq. (27)"),
    "S1": ("m/s2", "surge sliding surface, eq. (15)"),
    "S2": ("rad/s2", "yaw sliding surface, eq. (35)"),
    "ud": ("m/s", "desired surge velocity, eq. (8)"),
    "alpha_vd": ("m/s", "desired virtual velocity, eq. (9)"),
    "rd": ("rad/s", "desired yaw rate, eq. (26)"),
    "E": ("1", "sqrt(1 + xe^2 + ye^2), the normalisation of eqs. (8), (9)"),
    "Q1": ("m/s2", "Q1 of eq. (25)"),
    "Q2": ("rad/s2", "Q2 of eq. (35)"),
    "Q2_dot": ("rad/s3", "time derivative of Q2, used in eq. (41)"),
}
_STATE = (
    ("tau_u", "N", "integrated surge force (controller state ctrl[0])"),
    ("tau_r", "N.m", "integrated yaw torque (controller state ctrl[1])"),
    ("F1_hat", "N", "surge lumped-term estimate (controller state ctrl[2]), eq. (23)"),
    ("F2_hat", "N", "sway lumped-term estimate (controller state ctrl[3]), eq. (31)"),
    ("F3_hat", "N.m", "yaw lumped-term estimate (controller state ctrl[4]), eq. (43)"),
)


def _state(cfg: Config) -> list[tuple[str, str, str]]:
    """(name, FMI unit, description) of every controller state entry: the law's five, then the options' (forward
    supervisor, delay history), from symbolic.signals.state_entries."""
    extra = [
        (e.name, config_unit(e.unit, f"state.ctrl.{e.name}"), f"{e.meaning} (controller state ctrl[{i}])")
        for i, e in enumerate(state_entries(cfg))
        if i >= len(_STATE)
    ]
    return [*_STATE, *extra]


def status_description(cfg: Config) -> str:
    """The status variable's description: the configuration's bits (uuv_dsmc_status.h)."""
    bits = ", ".join(f"{b.value} {b.name}" for b in status.status_bits(cfg.options))
    return f"UUV_DSMC_* status bits of the last step (uuv_dsmc_status.h): {bits}"


# Each input's bound of the C API's domain (codegen/domain.py, printed in PREFIX_api.h).
_INPUT_BOUND = {
    **dict.fromkeys(("x", "y", "xd", "yd"), DOMAIN.pos),
    "psi": DOMAIN.psi,
    **dict.fromkeys(("u", "v", "xd_dot", "yd_dot"), DOMAIN.vel),
    "r": DOMAIN.yaw_rate,
    **dict.fromkeys(("xd_ddot", "yd_ddot"), DOMAIN.acc),
}


def config_unit(unit: str, where: str) -> str | None:
    """The FMI unit of a configuration field's unit string; KeyError naming the field if it has none yet."""
    if unit not in _CONFIG_UNITS:
        raise KeyError(f"{where}: unit {unit!r} has no FMI unit in codegen/fmu_model.py")
    return _CONFIG_UNITS[unit]


def config_constants(cfg: Config) -> list[tuple[str, Any, dataclasses.Field]]:
    """(FMU variable name, value, field) of every configuration field the FMU lists as a constant: each section
    the C is built from ([forward] only where forward is on), a field left out (options.tau_u_min None: what it
    stands for is another field's value) not listed. validation.fmu checks an FMU against exactly this list."""
    out = []
    sections = (cfg.vehicle, cfg.gains, cfg.options) + ((cfg.forward,) if cfg.options.forward else ())
    for section in sections:
        for f in dataclasses.fields(section):
            value = getattr(section, f.name)
            if value is not None:
                out.append((f"config.{section._section}.{f.name}", value, f))
    return out


def _config_vars(cfg: Config) -> list[Var]:
    """Every configuration field baked into the C, as a constant (listed, not settable)."""
    out = []
    for name, value, f in config_constants(cfg):
        doc, source = f.metadata["doc"], f.metadata["source"]
        if "flag" in f.metadata:
            out.append(Var(name, "Boolean", "local", "constant", f"{doc} ({source})", value))
        elif "choices" in f.metadata:
            out.append(Var(name, "String", "local", "constant", f"{doc} ({source})", value))
        elif "bounds" in f.metadata:  # an integer field (options.delay_steps): a count, unit "1"
            out.append(Var(name, "Integer", "local", "constant", f"{doc} ({source})", int(value)))
        else:
            unit = config_unit(f.metadata["unit"], name)
            out.append(Var(name, "Real", "local", "constant", f"{doc} ({source})", value, unit))
    return out


def model_variables(cfg: Config, precision: str) -> list[Var]:
    """The FMU's variables in modelDescription order (inputs, outputs, state, configuration)."""
    v: list[Var] = []
    for name, unit, doc in MEASUREMENT + REFERENCE:
        b = _INPUT_BOUND[name]
        doc = f"{doc}; C API domain |{name}| <= {b.limit:g} {b.unit} (outside: ERR_INPUT, tau held)"
        if name in ("x", "y", "xd", "yd"):
            pe = DOMAIN.pos_err
            doc += f", and |{pe.applies_to}| <= {pe.limit:g} {pe.unit}"
        v.append(Var(name, "Real", "input", "continuous", doc, 0.0, unit, name.upper(), b.limit))
    limits = "|tau_u| <= tau_u_max" if cfg.options.tau_u_symmetric else "tau_u_min <= tau_u <= tau_u_max"
    v.append(
        Var(
            "tau_u",
            "Real",
            "output",
            "discrete",
            f"surge force to apply until the next step, {limits}",
            0.0,
            "N",
            "TAU_U",
        )
    )
    v.append(
        Var(
            "tau_r",
            "Real",
            "output",
            "discrete",
            "yaw torque to apply until the next step, |tau_r| <= tau_r_max",
            0.0,
            "N.m",
            "TAU_R",
        )
    )
    v.append(Var("status", "Integer", "output", "discrete", status_description(cfg), 0, None, "STATUS"))
    for i, name in enumerate(DIAG):
        unit, doc = _DIAG[name]
        v.append(
            Var(
                name,
                "Real",
                "output",
                "discrete",
                f"{doc}; at the last valid step's inputs",
                0.0,
                unit,
                "DIAG0" if i == 0 else None,
            )
        )
    for i, (name, unit, doc) in enumerate(_STATE[2:]):
        v.append(
            Var(name, "Real", "output", "discrete", f"{doc} after the last step", 0.0, unit, "EST0" if i == 0 else None)
        )
    for i, (name, unit, doc) in enumerate(_state(cfg)):
        v.append(Var(f"state.ctrl.{name}", "Real", "local", "discrete", doc, 0.0, unit, "CTRL0" if i == 0 else None))
    v.append(
        Var(
            "state.tau_last_u",
            "Real",
            "local",
            "discrete",
            "last valid tau_u, output on an error step",
            0.0,
            "N",
            "TAU_LAST_U",
        )
    )
    v.append(
        Var(
            "state.tau_last_r",
            "Real",
            "local",
            "discrete",
            "last valid tau_r, output on an error step",
            0.0,
            "N.m",
            "TAU_LAST_R",
        )
    )
    v.append(
        Var("state.steps", "Integer", "local", "discrete", "steps taken (error steps not counted)", 0, None, "STEPS")
    )
    v.append(Var("precision", "String", "local", "constant", "real type of the embedded controller C", precision))
    v += _config_vars(cfg)
    return v


def value_references(variables: list[Var]) -> list[int]:
    """FMI value reference of each variable: its position among the variables of its type."""
    seen: dict[str, int] = {}
    refs = []
    for var in variables:
        refs.append(seen.get(var.type, 0))
        seen[var.type] = refs[-1] + 1
    return refs
