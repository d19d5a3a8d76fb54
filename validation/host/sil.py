"""The compiled controller, called through ctypes: uuv_dsmc_rhs and uuv_dsmc_step from a shared library.

Argument and result arrays are allocated once per :class:`CompiledController`
and reused; each call copies the inputs in and the outputs out, so returned
arrays are the caller's to keep.
"""

from __future__ import annotations

import ctypes
import tempfile
from pathlib import Path

import numpy as np

# The committed C: the checkout's generated/, or codegen/generated/ when installed (one rule, codegen/paths.py).
from codegen.paths import GENERATED
from codegen.functions import DIAG, rhs_outputs
from codegen.precision import DOUBLE
from symbolic.config import Config
from symbolic.guards import status_flag_names
from symbolic.signals import ETA, NU, REF, continuous_state, controller_state

from .build import build_shared

__all__ = ["GENERATED", "CompiledFunction", "CompiledController", "compile_generated"]


class CompiledFunction:
    """One CasADi-generated C function (double, casadi_int = int) with its work arrays."""

    def __init__(self, lib: ctypes.CDLL, name: str, in_sizes: tuple[int, ...], out_sizes: tuple[int, ...]):
        self.name = name
        self._fn = getattr(lib, name)
        self._fn.restype = ctypes.c_int
        sz = [ctypes.c_int() for _ in range(4)]
        work = getattr(lib, f"{name}_work")
        work.restype = ctypes.c_int
        if work(*map(ctypes.byref, sz)) != 0:
            raise RuntimeError(f"{name}_work failed")
        n_arg, n_res, n_iw, n_w = (s.value for s in sz)
        if n_arg < len(in_sizes) or n_res < len(out_sizes):
            raise RuntimeError(f"{name}: library has {n_arg} inputs/{n_res} outputs, expected {in_sizes}/{out_sizes}")
        self._ins = [np.zeros(n) for n in in_sizes]
        self._outs = [np.zeros(n) for n in out_sizes]
        dp = ctypes.POINTER(ctypes.c_double)
        self._arg = (dp * n_arg)(*[a.ctypes.data_as(dp) for a in self._ins])
        self._res = (dp * n_res)(*[a.ctypes.data_as(dp) for a in self._outs])
        self._iw = (ctypes.c_int * max(n_iw, 1))()
        self._w = (ctypes.c_double * max(n_w, 1))()

    def __call__(self, *args: np.ndarray) -> tuple[np.ndarray, ...]:
        for buf, a in zip(self._ins, args, strict=True):
            buf[:] = a
        if self._fn(self._arg, self._res, self._iw, self._w, 0) != 0:
            raise RuntimeError(f"{self.name} returned an error")
        return tuple(o.copy() for o in self._outs)


class CompiledController:
    """rhs(eta, nu, ctrl, ref) -> (ctrl_dot, diag[, mode][, pred]); step(eta, nu, ctrl, ref, dt) -> (ctrl_next, tau);
    step_status(eta, nu, ctrl, ref, dt) -> (ctrl_next, tau, flags): the export of ``cfg`` (default configuration)."""

    def __init__(self, library: Path, prefix: str = DOUBLE.prefix, cfg: Config | None = None):
        self.library = Path(library)
        self.cfg = cfg = cfg or Config()
        self._lib = ctypes.CDLL(str(self.library))
        n = len(controller_state(cfg))
        ins = (len(ETA), len(NU), n, len(REF))
        sizes = {"ctrl_dot": len(continuous_state(cfg)), "diag": len(DIAG), "mode": 1, "pred": len(ETA) + len(NU)}
        self.rhs = CompiledFunction(self._lib, f"{prefix}_rhs", ins, tuple(sizes[o] for o in rhs_outputs(cfg)))
        self.step = CompiledFunction(self._lib, f"{prefix}_step", (*ins, 1), (n, 2))
        self.step_status = CompiledFunction(
            self._lib, f"{prefix}_step_status", (*ins, 1), (n, 2, len(status_flag_names(cfg.options)))
        )


def compile_generated(
    source_dir: Path = GENERATED, build_dir: Path | None = None, name: str = DOUBLE.prefix, cfg: Config | None = None
) -> CompiledController:
    """Compile ``source_dir/NAME.c`` (the export of ``cfg``, default configuration)
    into a shared library and load it."""
    build_dir = Path(build_dir) if build_dir is not None else Path(tempfile.mkdtemp(prefix="uuv_dsmc_sil_"))
    lib = build_shared([Path(source_dir) / f"{name}.c"], build_dir / f"lib{name}.so")
    return CompiledController(lib, name, cfg)
