"""The tuner's decision variables: one table of gains with their search ranges, and the map to and from CMA-ES space.

CMA-ES searches the unit box [0, 1]^n; coordinate i maps to gain i
log-linearly between its ``low`` and ``high`` (every gain here is a positive
rate or weight whose effect scales multiplicatively, so equal steps in log
space are equal relative changes). A variable is tuned only where the
configuration has it: ``gamma1..3`` once :class:`symbolic.config.Gains`
defines them (issue 10), ``boundary_layer`` only when ``options.switching``
is ``sat`` or ``tanh`` (with ``sign`` it is unused).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from symbolic.config import Config, Gains, Options

__all__ = ["Variable", "VARIABLES", "active_variables", "encode", "decode", "gain_values"]


@dataclass(frozen=True)
class Variable:
    """One tuned gain: config section and field, search range [low, high], log-scaled or linear."""

    name: str
    section: str  # "gains" or "options"
    low: float
    high: float
    log: bool
    why: str  # the range's justification, printed in tune.md

    def __post_init__(self) -> None:
        if not (0 < self.low < self.high if self.log else self.low < self.high):
            raise ValueError(
                f"variable {self.name}: need 0 < low < high (log) or low < high, got [{self.low}, {self.high}]"
            )

    def to_unit(self, value: float) -> float:
        """The gain's coordinate in [0, 1] (values outside the range map outside [0, 1])."""
        if self.log:
            return (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (value - self.low) / (self.high - self.low)

    def from_unit(self, z: float) -> float:
        """The gain at coordinate ``z``, clipped into [low, high]."""
        z = min(max(float(z), 0.0), 1.0)
        if self.log:
            return float(math.exp(math.log(self.low) + z * (math.log(self.high) - math.log(self.low))))
        return float(self.low + z * (self.high - self.low))


# With the reference speed vp = 1 m/s of the paper's scenarios and tau_u_max = 2000 N:
_SPEED = (
    "commanded correction speed [m/s] far from the path (x/E -> 1): below 0.1 a 20 m start error takes "
    "longer than the 600 s horizon to remove; above 4 m/s surge damping 70 u + 100 u^2 reaches the 2000 N limit"
)
VARIABLES: tuple[Variable, ...] = (
    Variable("k1", "gains", 0.1, 4.0, True, "surge " + _SPEED + " (paper 1.7)"),
    Variable("k2", "gains", 0.1, 4.0, True, "sway virtual-velocity " + _SPEED + " (paper 1)"),
    Variable(
        "k3",
        "gains",
        0.01,
        5.0,
        True,
        "virtual-velocity error decay rate [1/s]: 100 s to 0.2 s time constant; the paper's 0.1 sits near the slow end",
    ),
    Variable(
        "c1",
        "gains",
        0.05,
        10.0,
        True,
        "surge surface slope [1/s]: 20 s to 0.1 s (ten control periods at dt = 0.01 s, "
        "the fastest the sampled law follows)",
    ),
    Variable("c2", "gains", 0.05, 10.0, True, "yaw surface slope [1/s], same span as c1"),
    Variable(
        "ks1",
        "gains",
        0.01,
        50.0,
        True,
        "surge switching rate [N/s]: per period it moves tau_u by ks1 dt, 1e-4 to 0.5 N at dt = 0.01 s, "
        "well below the 20 N disturbance bias: switching never dominates the input",
    ),
    Variable("ks2", "gains", 0.01, 50.0, True, "yaw switching rate [N m/s], same span as ks1"),
    Variable(
        "ws1",
        "gains",
        0.01,
        100.0,
        True,
        "surge reaching gain [kg/s^2]: four decades around the paper's 1 "
        "(the S1 decay rate ws1/m11 spans 5e-5 to 0.5 1/s)",
    ),
    Variable(
        "ws2", "gains", 0.01, 100.0, True, "yaw reaching gain [kg m^2/s^2], same span as ws1 (ws2/m33 up to 1.25 1/s)"
    ),
    Variable(
        "gamma1", "gains", 0.1, 10.0, True, "F1 adaptation gain: one decade either side of the paper's implicit 1"
    ),
    Variable("gamma2", "gains", 0.1, 10.0, True, "F2 adaptation gain, as gamma1"),
    Variable("gamma3", "gains", 0.1, 10.0, True, "F3 adaptation gain, as gamma1"),
    Variable(
        "boundary_layer",
        "options",
        1e-3,
        1.0,
        True,
        "phi of sat/tanh switching: from nearly sgn to a layer ten times the default 0.1",
    ),
)


def _has_field(cls: type, name: str) -> bool:
    return name in {f.name for f in dataclasses.fields(cls)}


def active_variables(cfg: Config) -> tuple[Variable, ...]:
    """The variables ``cfg`` has: gamma_i only where Gains defines them, the boundary layer only with sat/tanh."""
    out = []
    for v in VARIABLES:
        if v.section == "gains" and not _has_field(Gains, v.name):
            continue
        if v.name == "boundary_layer" and (not _has_field(Options, v.name) or cfg.options.switching == "sign"):
            continue
        out.append(v)
    return tuple(out)


def encode(cfg: Config, variables: tuple[Variable, ...]) -> np.ndarray:
    """``cfg``'s gains as a point of the unit box (clipped into it: a start outside the ranges starts at the edge)."""
    return np.clip([v.to_unit(getattr(getattr(cfg, v.section), v.name)) for v in variables], 0.0, 1.0)


def decode(z: np.ndarray, base: Config, variables: tuple[Variable, ...]) -> Config:
    """``base`` with the gains at unit-box point ``z`` (validated by Config like any other)."""
    if len(z) != len(variables):
        raise ValueError(f"point of dimension {len(z)} for {len(variables)} variables")
    changes: dict[str, dict[str, float]] = {"gains": {}, "options": {}}
    for v, zi in zip(variables, z):
        changes[v.section][v.name] = v.from_unit(zi)
    return dataclasses.replace(
        base,
        gains=dataclasses.replace(base.gains, **changes["gains"]),
        options=dataclasses.replace(base.options, **changes["options"]),
    )


def gain_values(cfg: Config, variables: tuple[Variable, ...]) -> dict[str, float]:
    """name -> value of every tuned variable in ``cfg``."""
    return {v.name: float(getattr(getattr(cfg, v.section), v.name)) for v in variables}
