"""The test vehicle as a Python plant (:mod:`validation.sim.plants.protocol`):
``--plant validation.sim.vehicles.twin_plant:TwinPlant``.

It evaluates the very CasADi functions the plant FMU is compiled from
(:func:`~.twin.model_functions`), through CasADi's own evaluator, so the Python
plant and the FMU agree to rounding. A period ``dt`` is ``ceil(dt / H_MAX)``
RK4 steps of ``dt / n``, as the FMU's doStep takes them.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, Mapping, Sequence

import numpy as np

from .twin import H_MAX, PARAMETERS, STARTS, TwinParams, model_functions, parameter_vector

__all__ = ["TwinPlant"]


class _Call:
    """A CasADi function through its buffer interface (about a microsecond a call instead of ~50 through DM)."""

    def __init__(self, fn: Any):
        self._buf, self._eval = fn.buffer()
        self.ins = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.out = np.zeros(fn.nnz_out(0))
        for i, a in enumerate(self.ins):
            self._buf.set_arg(i, memoryview(a))
        self._buf.set_res(0, memoryview(self.out))

    def __call__(self, *args: Any) -> np.ndarray:
        for dst, src in zip(self.ins, args):
            dst[:] = src
        self._eval()
        return self.out.copy()


@lru_cache(maxsize=1)
def _functions() -> tuple[Any, Any, Any]:
    return model_functions()


class TwinPlant:
    """The twin-thruster test vehicle, nominal constants (:class:`~.twin.TwinParams`) unless set."""

    def __init__(self) -> None:
        init, step, output = _functions()
        self._init, self._step, self._output = _Call(init), _Call(step), _Call(output)
        self.parameters: dict[str, float] = dict(zip(PARAMETERS[: -len(STARTS)], parameter_vector(TwinParams())))
        self._p = np.array(parameter_vector(TwinParams()))
        self._x = np.zeros(8)

    def set_parameters(self, values: Mapping[str, float]) -> None:
        for name, value in values.items():
            if name not in self.parameters:
                raise KeyError(f"TwinPlant has no parameter {name!r}")
            self._p[PARAMETERS.index(name)] = float(value)

    def reset(self, eta: Sequence[float], nu: Sequence[float]) -> None:
        self._p[-len(STARTS) :] = [*eta, *nu]
        self._x = self._init(self._p)

    def step(self, tau: Sequence[float], dt: float) -> tuple[list[float], list[float]]:
        n = max(1, math.ceil(dt / H_MAX))
        h = dt / n
        for _ in range(n):
            self._x = self._step(self._x, tau, self._p, h)
        return self._x[:3].tolist(), self._x[3:6].tolist()

    def thrust(self) -> tuple[float, float]:
        y = self._output(self._x, self._p)
        return float(y[6]), float(y[7])
