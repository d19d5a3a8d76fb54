"""A second, independent FMI importer: Ecos (C++ co-simulation engine, fmi4c inside), through ``ecospy``.

Optional: ``pip install ecospy`` (its library also needs ``apt-get install
libtbb12``). :class:`EcosController` offers the calls of
:class:`validation.fmu.slave.FmuController` that the closed loop uses, so
:func:`validation.fmu.loop.run_fmu` drives either importer. Ecos steps with
the fixed step size given at construction and names variables
``instance::variable``.
"""

from __future__ import annotations

from pathlib import Path

from .slave import FMI_OK, INPUTS

__all__ = ["ecos_unavailable", "EcosController"]


def ecos_unavailable() -> str | None:
    """Why Ecos cannot be used here (None if it can)."""
    try:
        import ecospy  # noqa: F401  (loads libecosc: fails without its shared libraries)
    except ImportError:
        return "ecospy is not installed (pip install ecospy)"
    except OSError as exc:  # the wheel's library is there but a dependency (libtbb) is not
        return f"ecospy's library does not load ({exc}); apt-get install libtbb12"
    return None


class EcosController:
    """The FMU as the one model ``ctl`` of an Ecos co-simulation stepping by ``dt``."""

    name = "ctl"

    def __init__(self, fmu: Path, dt: float):
        from ecospy import EcosSimulation, EcosSimulationStructure

        self.dt = dt
        self._structure = EcosSimulationStructure()
        self._structure.add_model(self.name, str(fmu))
        self.sim = EcosSimulation(structure=self._structure, step_size=dt)

    def _id(self, variable: str) -> str:
        return f"{self.name}::{variable}"

    def initialize(self, start_time: float = 0.0) -> None:
        if start_time != 0.0:
            raise ValueError("the Ecos run starts at t = 0")
        self.sim.init()

    def set_inputs(self, meas, ref) -> None:
        for name, value in zip(INPUTS, [*meas, *ref], strict=True):
            self.sim.set_real(self._id(name), float(value))

    def do_step(self, t: float, dt: float) -> int:
        """One Ecos step (its own fixed step: ``dt`` must be the constructor's)."""
        if dt != self.dt:
            raise ValueError(f"Ecos steps by {self.dt} s, not {dt} s")
        self.sim.step()
        return FMI_OK

    def tau(self) -> list[float]:
        return self.real("tau_u", "tau_r")

    def real(self, *names: str) -> list[float]:
        return [self.sim.get_real(self._id(n)) for n in names]

    def integer(self, *names: str) -> list[int]:
        return [self.sim.get_integer(self._id(n)) for n in names]

    def close(self) -> None:
        self.sim.terminate()
        self.sim.free()
        self._structure.free()
