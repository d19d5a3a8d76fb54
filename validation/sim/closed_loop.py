"""The closed loop in C: build ``csrc/closed_loop.c`` with the controller and an emitted plant, call it per run.

The build folder receives ``uuv_plant.c``/``.h`` (the RK4 plant step of
:func:`validation.sim.plant.plant_step_function`, emitted by CasADi from
symbolic/model.py with the plant's numbers baked in) and the shared library.
The controller is the committed ``generated/uuv_dsmc.c`` when the
configuration is the default one it was exported from; any other
configuration (e.g. ``--variant corrected``) is exported into the build
folder first, never into ``generated/``.
"""

from __future__ import annotations

import ctypes
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from symbolic.config import Config

from validation.host.build import build_shared
from .plant import PlantSpec, plant_step_function
from validation.host.sil import GENERATED

__all__ = ["CSRC", "controller_source_dir", "emit_plant", "ClosedLoop", "build_closed_loop"]

CSRC = Path(__file__).resolve().parent / "csrc"


def controller_source_dir(cfg: Config, build_dir: Path) -> Path:
    """Folder holding ``uuv_dsmc.c``/``.h`` for ``cfg``: generated/ for the default config, else a fresh export."""
    if cfg == Config():
        return GENERATED
    from codegen.export import export  # only needed for non-default configurations

    out = Path(build_dir) / "controller"
    export(cfg, out)
    return out


def emit_plant(plant: PlantSpec, substeps: int, build_dir: Path) -> Path:
    """Write ``uuv_plant.c`` and ``uuv_plant.h`` (function ``uuv_plant_step``) into ``build_dir``."""
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator("uuv_plant.c", {"with_header": True, "casadi_int": "int"})
    cg.add(plant_step_function(plant, substeps))
    cg.generate(str(build_dir) + "/")
    return build_dir / "uuv_plant.c"


class ClosedLoop:
    """``uuv_closed_loop`` from a built library, for one plant and one number of RK4 substeps."""

    def __init__(self, library: Path, plant: PlantSpec, substeps: int):
        self.library, self.plant, self.substeps = Path(library), plant, substeps
        self._lib = ctypes.CDLL(str(self.library))
        fn = self._lib.uuv_closed_loop
        dp = ctypes.POINTER(ctypes.c_double)
        fn.argtypes = [ctypes.c_int, ctypes.c_double, dp, dp, dp, dp, dp, dp]
        fn.restype = ctypes.c_int
        self._fn = fn
        #: Entries of the controller state (symbolic.signals.controller_state of the configuration it was built for).
        self.n_ctrl = int(self._lib.uuv_closed_loop_n_ctrl())

    def run(
        self,
        dt: float,
        t: np.ndarray,
        ref: np.ndarray,
        lam: np.ndarray,
        X: np.ndarray,
        ctrl: np.ndarray,
        tau: np.ndarray,
    ) -> int:
        """Fill X[1:], ctrl[1:], tau in place; returns the completed steps (see closed_loop.c)."""
        n = len(t) - 1
        shapes = {
            "ref": (ref, (n + 1, 6)),
            "lam": (lam, (n, 3)),
            "X": (X, (n + 1, 6)),
            "ctrl": (ctrl, (n + 1, self.n_ctrl)),
            "tau": (tau, (n, 2)),
        }
        for name, (a, shape) in shapes.items():
            if a.shape != shape or a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError(f"{name}: need a C-contiguous float64 array of shape {shape}, got {a.shape} {a.dtype}")
        t = np.ascontiguousarray(t, dtype=np.float64)
        dp = ctypes.POINTER(ctypes.c_double)
        done = self._fn(n, float(dt), *(a.ctypes.data_as(dp) for a in (t, ref, lam, X, ctrl, tau)))
        if done < 0:
            raise RuntimeError("a generated function in the closed loop reported an error")
        return done


def build_closed_loop(
    cfg: Config, plant: PlantSpec, substeps: int = 1, build_dir: Path | None = None, controller_dir: Path | None = None
) -> ClosedLoop:
    """Emit the plant, pick the controller source for ``cfg``, compile everything into one library.

    ``controller_dir``: a folder already holding the export of ``cfg`` (e.g. the
    main job's --out); by default generated/ or a fresh export, as above.
    """
    build_dir = Path(build_dir) if build_dir is not None else Path(tempfile.mkdtemp(prefix="uuv_closed_loop_"))
    ctl_dir = Path(controller_dir) if controller_dir is not None else controller_source_dir(cfg, build_dir)
    plant_c = emit_plant(plant, substeps, build_dir)
    lib = build_shared(
        [CSRC / "closed_loop.c", ctl_dir / "uuv_dsmc.c", plant_c],
        build_dir / "libuuv_closed_loop.so",
        extra_flags=(f"-I{ctl_dir}", f"-I{build_dir}"),
    )
    return ClosedLoop(lib, plant, substeps)
