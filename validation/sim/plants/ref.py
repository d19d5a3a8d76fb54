"""Which plant a run simulates: :class:`PlantRef`, small and picklable, travelling with every run to the workers.

``--plant`` takes ``builtin`` (the default: model (1) in the compiled loop),
``module:factory`` (a Python plant, :mod:`.protocol`) or a ``.fmu`` file (a
plant FMU, :mod:`.fmu`). :func:`parse_plant` checks the argument on the
client, before any work, and returns the reference the workers bind
(:mod:`.bind`): for an FMU the file's bytes travel with it (a task's runs
share one bytes object, which pickle sends once), so workers need no shared
filesystem; a Python plant's module must be importable on them.
"""

from __future__ import annotations

import hashlib
import importlib.util
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

from .protocol import COEFFICIENTS, CURRENT, PlantError, check_plant, load_factory

__all__ = ["PlantRef", "BUILTIN", "BUILTIN_NAME", "parse_plant", "applied_draws", "parameter_values"]

BUILTIN_NAME = "builtin"


@dataclass(frozen=True)
class PlantRef:
    """A plant: ``kind`` builtin, python or fmu; ``name`` (module:factory, or the FMU's file name); ``digest`` (a
    hash of the Python module's source, or of the FMU's bytes); the exposed ``parameters`` (name, nominal value);
    whether it reports ``thrust``; ``data``, the FMU's bytes (not compared: the digest is)."""

    kind: str
    name: str = ""
    digest: str = ""
    parameters: tuple[tuple[str, float], ...] = ()
    thrust: bool = False
    data: bytes = field(default=b"", repr=False, compare=False)

    @property
    def builtin(self) -> bool:
        return self.kind == BUILTIN_NAME

    @property
    def label(self) -> str:
        """The table's ``plant`` column: ``builtin``, ``module:factory`` or ``FILE.fmu@<hash>``."""
        if self.builtin:
            return BUILTIN_NAME
        return self.name if self.kind == "python" else f"{self.name}@{self.digest[:12]}"

    @property
    def identity(self) -> str:
        """What decides the plant's runs (the campaign's identity): kind, name and the full content hash."""
        return BUILTIN_NAME if self.builtin else f"{self.kind} {self.name} sha256:{self.digest}"

    @property
    def key(self) -> tuple[str, str, str]:
        """What a worker caches a bound plant by."""
        return (self.kind, self.name, self.digest)


#: The default plant: model (1) with the drawn coefficients, disturbance (45) and current, in the compiled loop.
BUILTIN = PlantRef(BUILTIN_NAME, thrust=True)


def _module_digest(target: str) -> str:
    """SHA-256 of the source of ``module`` in ``module:factory`` (empty if it has no source file)."""
    spec = importlib.util.find_spec(target.partition(":")[0])
    origin = getattr(spec, "origin", None)
    if origin and Path(origin).is_file():
        return hashlib.sha256(Path(origin).read_bytes()).hexdigest()
    return ""


def parse_plant(arg: str | None, where: str = "--plant") -> PlantRef:
    """The plant ``--plant ARG`` names (None or ``builtin``: :data:`BUILTIN`); PlantError, one line, if unusable.

    A Python plant is imported, built and tried (:func:`~.protocol.check_plant`); an FMU is read and its
    model description checked against the plant contract (:func:`~.fmu.check_fmu`).
    """
    if arg is None or arg == BUILTIN_NAME:
        return BUILTIN
    if arg.endswith(".fmu") or Path(arg).is_file():
        from .fmu import check_fmu  # fmpy only where an FMU is given

        path = Path(arg)
        info = check_fmu(path, f"{where} {arg}")
        data = path.read_bytes()
        return PlantRef("fmu", path.name, hashlib.sha256(data).hexdigest(), info.parameters, info.thrust, data)
    factory = load_factory(arg, where)
    try:
        plant = factory()
    except Exception as exc:
        raise PlantError(
            f"{where} {arg}: calling {arg.partition(':')[2]}() raised {type(exc).__name__}: {exc}"
        ) from None
    info = check_plant(plant, f"{where} {arg}")
    return PlantRef("python", arg, _module_digest(arg), info.parameters, info.thrust)


def applied_draws(plant: PlantRef) -> str:
    """The table's ``plant_applied`` column: which of a run's plant draws act on ``plant``.

    The built-in plant: ``all`` (the coefficient factors, disturbance (45), the current); an external one: the
    drawn columns that set one of its exposed parameters (``f_m, ..., current_speed, current_direction``), or
    ``none``.
    """
    if plant.builtin:
        return "all"
    names = {n for n, _ in plant.parameters}
    cols = [f"f_{c}" for c in COEFFICIENTS if c in names] + [c for c in CURRENT if c in names]
    return ", ".join(cols) if cols else "none"


def parameter_values(plant: PlantRef, factors: Mapping[str, float], current: Mapping[str, float]) -> dict[str, float]:
    """The run's value of every exposed parameter: nominal x ``factors[name]`` for a coefficient of model (1),
    ``current[name]`` for the current, the nominal value otherwise."""
    out = {}
    for name, nominal in plant.parameters:
        if name in factors:
            out[name] = nominal * factors[name]
        elif name in current:
            out[name] = float(current[name])
        else:
            out[name] = nominal
    return out
