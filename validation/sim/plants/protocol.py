"""The Python plant protocol: what ``--plant module:factory`` names (the campaign, the tuner, ``validation.reproduce``).

A plant is any object with two methods; ``factory`` is a callable of no
argument that returns a new one (a class is a factory)::

    class MyVehicle:
        def reset(self, eta, nu):
            '''Start a run at pose eta = (x, y, psi) [m, m, rad] with body velocity nu = (u, v, r)
            [m/s, m/s, rad/s], over ground (what a bottom-locked DVL measures).'''

        def step(self, tau, dt):
            '''Apply tau = (tau_u [N], tau_r [N m]), the controller's output, held over dt [s];
            return (eta, nu) at the end of the period, 3 + 3 floats.'''

and, optionally,

* ``thrust() -> (float, float)``: the surge force [N] and yaw moment [N m]
  the plant's actuators delivered at the end of the last step (after their
  saturation and lag), for the logs (:attr:`LoopResult.thrust`, the replay's
  row);
* ``parameters``: a mapping name -> nominal value of the parameters the plant
  exposes, with ``set_parameters(values)`` that takes such a mapping (every
  exposed name) and applies it from the next ``reset`` on. The campaign
  multiplies each exposed parameter named like a coefficient of model (1)
  (``m, Iz, X_udot, Y_vdot, N_rdot, X_u, X_uu, Y_v, Y_vv, N_r, N_rr``) by the
  run's drawn factor ``f_<name>``, and sets ``current_speed`` [m/s] and
  ``current_direction`` [rad] to the run's drawn current; every other
  parameter keeps its nominal value. A plant without ``parameters`` runs as
  it is in every run (the table's ``plant_applied`` column says which draws
  acted on the plant).

What the loop does around it is the built-in plant's: the controller reads
the plant's state ``delay`` periods ago plus the drawn sensor noise, and the
actuator lag, when drawn, acts between the controller and the plant (the
plant receives the lag's exact mean over each period). The disturbance (45)
is a force inside the built-in model (1) and does not reach an external plant:
such a plant brings its own environment.

Where it runs: every worker process imports ``module`` and calls ``factory()``
once per thread, then reuses the object run after run (``reset`` starts
each), so ``module`` must be importable on every worker: installed in the
workers' environment or on their ``PYTHONPATH`` (a local cluster's workers
inherit the command's ``sys.path``, its working folder included). The
campaign's identity holds ``module:factory`` and a hash of the module's
source file, so a resumed campaign never mixes two versions of a plant.

The loop calls ``step`` from C through a ctypes callback once per control
period: a Python plant is far slower than the compiled ones (the rates are
in docs/campaign.md); for campaigns and tuning, export the plant as an FMU.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Protocol, Sequence, runtime_checkable

__all__ = ["Plant", "PlantError", "PlantInfo", "COEFFICIENTS", "CURRENT", "load_factory", "check_plant"]

#: Exposed parameters the campaign scales by its drawn coefficient factors (model (1)'s names, VehicleParams order).
COEFFICIENTS = ("m", "Iz", "X_udot", "Y_vdot", "N_rdot", "X_u", "X_uu", "Y_v", "Y_vv", "N_r", "N_rr")
#: Exposed parameters the campaign sets to its drawn current: speed [m/s], direction it flows toward [rad].
CURRENT = ("current_speed", "current_direction")


class PlantError(ValueError):
    """An external plant cannot be used: one line naming it and what is wrong."""


@runtime_checkable
class Plant(Protocol):
    """The two methods every plant has (the module docstring has the optional ones)."""

    def reset(self, eta: tuple[float, float, float], nu: tuple[float, float, float]) -> None: ...

    def step(self, tau: tuple[float, float], dt: float) -> tuple[Sequence[float], Sequence[float]]: ...


@dataclass(frozen=True)
class PlantInfo:
    """What a checked plant offers: its exposed nominal parameters (name order kept) and whether it reports thrust."""

    parameters: tuple[tuple[str, float], ...]
    thrust: bool


def load_factory(target: str, where: str = "--plant") -> Callable[[], Any]:
    """The callable ``module:factory`` names; PlantError (one line) if it cannot be imported or is not callable."""
    module, sep, name = target.partition(":")
    if not sep or not module or not name:
        raise PlantError(f"{where} {target}: give module:factory (a Python plant) or a .fmu file (a plant FMU)")
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise PlantError(
            f"{where} {target}: cannot import {module} ({exc}); it must be importable here and on every "
            "worker (installed, or on PYTHONPATH)"
        ) from None
    except Exception as exc:  # the module's own code failed: say so in one line
        raise PlantError(f"{where} {target}: importing {module} raised {type(exc).__name__}: {exc}") from None
    obj: Any = mod
    for part in name.split("."):
        if not hasattr(obj, part):
            raise PlantError(f"{where} {target}: {module} has no attribute {name}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise PlantError(f"{where} {target}: {name} is not callable (it must return a plant object)")
    return obj


def _floats(value: Any, n: int) -> list[float] | None:
    try:
        out = [float(x) for x in value]
    except (TypeError, ValueError):
        return None
    return out if len(out) == n else None


def check_plant(plant: Any, where: str) -> PlantInfo:
    """PlantInfo of ``plant``; PlantError naming ``where`` and the first thing of the protocol it lacks or breaks.

    Besides the methods' presence, one trial: ``reset`` at rest at the origin, one ``step`` of 0.01 s with zero
    input, which must return (eta, nu) as 3 + 3 finite numbers (and ``thrust()`` two numbers where offered).
    """
    for method in ("reset", "step"):
        if not callable(getattr(plant, method, None)):
            raise PlantError(
                f"{where}: the plant has no {method}() method (the protocol: reset(eta, nu), "
                "step(tau, dt) -> (eta, nu); docs/plants.md)"
            )
    params: tuple[tuple[str, float], ...] = ()
    raw = getattr(plant, "parameters", None)
    if raw is not None:
        if not isinstance(raw, Mapping):
            raise PlantError(
                f"{where}: the plant's parameters must be a mapping name -> nominal value, got {type(raw).__name__}"
            )
        for name, value in raw.items():
            if (
                not isinstance(name, str)
                or isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
            ):
                raise PlantError(f"{where}: parameter {name!r} = {value!r}: parameters map names to finite numbers")
            params += ((name, float(value)),)
        if not callable(getattr(plant, "set_parameters", None)):
            raise PlantError(f"{where}: the plant exposes parameters but has no set_parameters(values) method")
    thrust = callable(getattr(plant, "thrust", None))
    try:
        if params:
            plant.set_parameters(dict(params))
        plant.reset((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        out = plant.step((0.0, 0.0), 0.01)
    except Exception as exc:
        raise PlantError(f"{where}: a trial reset and step at rest raised {type(exc).__name__}: {exc}") from None
    if not (isinstance(out, (tuple, list)) and len(out) == 2):
        raise PlantError(f"{where}: step(tau, dt) must return (eta, nu), got {type(out).__name__}")
    eta, nu = _floats(out[0], 3), _floats(out[1], 3)
    if eta is None or nu is None or not all(map(math.isfinite, eta + nu)):
        raise PlantError(
            f"{where}: step(tau, dt) must return eta = (x, y, psi) and nu = (u, v, r), 3 + 3 finite "
            f"numbers; got {out!r}"
        )
    if thrust:
        try:
            th = _floats(plant.thrust(), 2)
        except Exception as exc:
            raise PlantError(f"{where}: thrust() raised {type(exc).__name__}: {exc}") from None
        if th is None:
            raise PlantError(f"{where}: thrust() must return (surge force [N], yaw moment [N m])")
    return PlantInfo(params, thrust)
