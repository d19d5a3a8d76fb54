"""Tiny Python plants for the protocol's tests (``--plant tests.sim.tiny_plant:Paper`` and friends).

:class:`Paper` is the built-in plant, model (1), written against the protocol:
:func:`validation.sim.plant.plant_step` over Python floats, its eleven
coefficients exposed as parameters (so the campaign's factors reach them), no
disturbance (45). With the same draws it must give the built-in loop's runs.
"""

from __future__ import annotations

from dataclasses import fields

from symbolic.config import VehicleParams
from validation.sim.plant import MATH, PlantSpec, plant_step


class Paper:
    def __init__(self) -> None:
        self.parameters = {f.name: float(getattr(VehicleParams(), f.name)) for f in fields(VehicleParams)}
        self._spec = PlantSpec(VehicleParams(), (0.0, 0.0, 0.0))
        self._x: tuple = (0.0,) * 6

    def set_parameters(self, values):
        self._spec = PlantSpec(VehicleParams(**values), (0.0, 0.0, 0.0))

    def reset(self, eta, nu):
        self._x = (*eta, *nu)

    def step(self, tau, dt):
        self._x = plant_step(MATH, self._spec, self._x, tau, (0.0, 0.0, 0.0), 0.0, dt)
        return self._x[:3], self._x[3:]


class Breaks(Paper):
    """Fails at its 50th step: the run must stop with the plant's own error, not hang or pass."""

    def reset(self, eta, nu):
        super().reset(eta, nu)
        self._k = 0

    def step(self, tau, dt):
        self._k += 1
        if self._k == 50:
            raise ValueError("thruster 2 overheated")
        return super().step(tau, dt)


class NoStep:
    def reset(self, eta, nu):
        pass


class BadStep(NoStep):
    def step(self, tau, dt):
        return (0.0, 0.0)


class Recorder(Paper):
    """Paper, keeping every input it received (in this process: ``Recorder.received``)."""

    received: list = []

    def reset(self, eta, nu):
        super().reset(eta, nu)
        Recorder.received = []

    def step(self, tau, dt):
        Recorder.received.append(tuple(tau))
        return super().step(tau, dt)
