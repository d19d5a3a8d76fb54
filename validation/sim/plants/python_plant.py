"""A Python plant (:mod:`.protocol`) behind the campaign loop's :class:`PlantInterface`: two ctypes callbacks.

The C loop calls ``reset`` once a run and ``step`` once a control period;
each call enters Python (about a microsecond of ctypes, plus the plant's own
code). An exception inside the plant (Ctrl-C included) is caught in the
callback, which reports a failure to the loop; the loop stops the run and
:meth:`PythonPlant.failure` gives the exception back, to be raised.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..campaign_loop import PLANT_RESET, PLANT_STEP, PlantInterface
from .protocol import load_factory

__all__ = ["PythonPlant"]


class PythonPlant:
    """``factory()``'s plant, stepped by the C loop; :attr:`interface` is what the loop takes."""

    def __init__(self, target: str):
        self.target = target
        self.plant = load_factory(target)()
        self._thrust = getattr(self.plant, "thrust", None) if callable(getattr(self.plant, "thrust", None)) else None
        self._error: BaseException | None = None
        self._reset = PLANT_RESET(self._on_reset)  # kept: the loop holds only their addresses
        self._step = PLANT_STEP(self._on_step)
        self.interface = PlantInterface(None, self._reset, self._step)

    def configure(self, values: Mapping[str, float]) -> None:
        """The exposed parameters' values from the next run on."""
        if values:
            self.plant.set_parameters(dict(values))

    def _on_reset(self, ctx: Any, x0: Any, t0: float, dt: float) -> int:
        self._error = None
        try:
            self.plant.reset((x0[0], x0[1], x0[2]), (x0[3], x0[4], x0[5]))
            return 0
        except BaseException as exc:  # handed back to the caller by failure(); nothing may cross the C frames
            self._error = exc
            return 1

    def _on_step(self, ctx: Any, t: float, dt: float, tau: Any, x_next: Any, thrust: Any) -> int:
        try:
            eta, nu = self.plant.step((tau[0], tau[1]), dt)
            x_next[0], x_next[1], x_next[2] = (float(v) for v in eta)
            x_next[3], x_next[4], x_next[5] = (float(v) for v in nu)
            if self._thrust is not None:
                thrust[0], thrust[1] = (float(v) for v in self._thrust())
            else:
                thrust[0] = thrust[1] = math.nan
            return 0
        except BaseException as exc:
            self._error = exc
            return 1

    def failure(self) -> BaseException:
        """What stopped the last run: the plant's exception (re-raise it), or a RuntimeError naming the plant."""
        if isinstance(self._error, (KeyboardInterrupt, SystemExit)):
            return self._error
        if self._error is not None:
            err = RuntimeError(f"Python plant {self.target}: {type(self._error).__name__}: {self._error}")
            err.__cause__ = self._error
            return err
        return RuntimeError(f"Python plant {self.target}: its reset or step failed")
