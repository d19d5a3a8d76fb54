"""A worker's bound external plants: one per plant and thread, built on first use and reused run after run.

Binding a Python plant imports its module and calls its factory; binding a
plant FMU unpacks it into the cache and loads its binary through the driver
(:mod:`.fmu`). Both keep state between a run's steps, so a thread of a worker
owns its own instance (a Dask worker may run several threads).
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any, Mapping, Protocol

from ..cache import cache_root
from ..campaign_loop import PlantInterface
from .ref import PlantRef

__all__ = ["BoundPlant", "bind_plant"]


class BoundPlant(Protocol):
    """What the engine needs of a bound plant."""

    interface: PlantInterface

    def configure(self, values: Mapping[str, float]) -> None: ...

    def failure(self) -> BaseException: ...


_LOCAL = threading.local()


def bind_plant(ref: PlantRef, cache_dir: Path | None = None) -> Any:
    """This thread's instance of the external plant ``ref`` (a :class:`BoundPlant`)."""
    if ref.builtin:
        raise ValueError("the built-in plant is not bound: the loop runs it itself")
    cache = getattr(_LOCAL, "plants", None)
    if cache is None:
        cache = _LOCAL.plants = {}
    key = (ref.key, str(cache_root(cache_dir)))
    if key not in cache:
        if ref.kind == "python":
            from .python_plant import PythonPlant

            cache[key] = PythonPlant(ref.name)
        elif ref.kind == "fmu":
            from .fmu import open_fmu_plant

            cache[key] = open_fmu_plant(ref.name, ref.data, ref.digest, cache_dir)
        else:
            raise ValueError(f"plant kind {ref.kind!r}: builtin, python or fmu")
    return cache[key]
