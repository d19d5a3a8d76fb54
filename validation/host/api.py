"""The generated C API (uuv_dsmc_api.h, uuv_dsmc_f32_api.h) called from Python through ctypes.

Mirrors the header's structs field by field, so tests and tools can drive
``*_ctl_init`` / ``*_ctl_step`` exactly as firmware does, including with null
pointers, NaN and denormal inputs.
"""

from __future__ import annotations

import ctypes
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from codegen import status
from codegen.domain import DOMAIN
from codegen.precision import DOUBLE, PRECISIONS, Precision
from symbolic.config import Config
from symbolic.signals import ETA, NU, REF, controller_state

from .build import build_shared
from .sil import GENERATED

__all__ = ["STATUS", "ERROR_MASK", "StepResult", "CompiledApi", "compile_api", "in_domain"]

#: The status bits by name (after UUV_DSMC_), from the table uuv_dsmc_status.h is rendered from: every bit of any
#: configuration (APPROACH only where options.forward; each has one position in all of them).
STATUS = {b.name: b.value for b in status.EVERY_BIT}
ERROR_MASK = status.ERROR_MASK


#: The ctypes type of each C real type.
_CTYPE = {"double": ctypes.c_double, "float": ctypes.c_float}


def _structs(real: type[ctypes._SimpleCData], n_ctrl: int):
    class Measurement(ctypes.Structure):
        _fields_ = [(n, real) for n in ETA + NU]

    class Reference(ctypes.Structure):
        _fields_ = [(n, real) for n in REF]

    class Output(ctypes.Structure):
        _fields_ = [("tau_u", real), ("tau_r", real), ("status", ctypes.c_uint32)]

    class State(ctypes.Structure):
        _fields_ = [
            ("ctrl", real * n_ctrl),
            ("tau_last", real * 2),
            ("steps", ctypes.c_uint32),
            ("status", ctypes.c_uint32),
        ]

    return Measurement, Reference, Output, State


@dataclass(frozen=True)
class StepResult:
    status: int
    tau: np.ndarray  # (tau_u, tau_r) written to the output struct
    state_before: bytes
    state_after: bytes


class CompiledApi:
    """One precision of the API in a library built by :func:`compile_api` from the export of ``cfg``
    (default: the default configuration); the state struct holds ``controller_state(cfg)``."""

    def __init__(self, library: Path, precision: Precision = DOUBLE, cfg: Config | None = None):
        if not isinstance(precision, Precision):
            raise TypeError(f"precision: a codegen.precision.Precision, got {precision!r}")
        self.precision = precision
        self.prefix = precision.prefix
        self.cfg = cfg or Config()
        self.real = _CTYPE[precision.real]
        self.Measurement, self.Reference, self.Output, self.State = _structs(self.real, len(controller_state(self.cfg)))
        lib = ctypes.CDLL(str(library))
        self._init = getattr(lib, precision.symbol("ctl_init"))
        self._init.restype = None
        self._step = getattr(lib, precision.symbol("ctl_step"))
        self._step.restype = ctypes.c_uint32
        self._step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, self.real, ctypes.c_void_p]
        self.state = self.State()
        self._init(ctypes.byref(self.state))

    def reset(self, ctrl: np.ndarray | None = None) -> None:
        self._init(ctypes.byref(self.state))
        if ctrl is not None:
            for i, c in enumerate(ctrl):
                self.state.ctrl[i] = c

    def state_bytes(self) -> bytes:
        return bytes(self.state)

    @property
    def ctrl(self) -> np.ndarray:
        return np.array(self.state.ctrl[:])

    def step(self, eta, nu, ref, dt: float, *, null: str | None = None) -> StepResult:
        """One ``ctl_step``; ``null`` in {'state', 'meas', 'ref', 'out'} passes that pointer as NULL."""
        meas = self.Measurement(*eta, *nu)
        refs = self.Reference(*ref)
        out = self.Output(np.nan, np.nan, 0xFFFFFFFF)
        ptrs = {
            "state": ctypes.byref(self.state),
            "meas": ctypes.byref(meas),
            "ref": ctypes.byref(refs),
            "out": ctypes.byref(out),
        }
        if null is not None:
            ptrs[null] = None
        before = self.state_bytes()
        status = self._step(ptrs["state"], ptrs["meas"], ptrs["ref"], dt, ptrs["out"])
        return StepResult(int(status), np.array([out.tau_u, out.tau_r]), before, self.state_bytes())


def in_domain(real: type[ctypes._SimpleCData], eta, nu, ref, dt: float, cfg: Config | None = None) -> bool:
    """Whether ctl_step of precision ``real`` accepts these inputs: the header's domain, in that precision.

    Written from codegen.domain (the numbers the header prints), not from the
    C: the differences x - xd, y - yd are taken in ``real`` as the C does.
    """
    t = np.float32 if real is ctypes.c_float else np.float64
    dt_max = (cfg or Config()).options.dt_max
    d = DOMAIN

    def ok(val, bound) -> bool:
        return bool(-t(bound.limit) <= val <= t(bound.limit))  # False for NaN

    with np.errstate(all="ignore"):  # float32: beyond FLT_MAX rounds to Inf, as in C
        x, y, psi = (t(a) for a in eta)
        u, v, r = (t(a) for a in nu)
        xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot = (t(a) for a in ref)
        return (
            all(ok(p, d.pos) for p in (x, y, xd, yd))
            and ok(x - xd, d.pos_err)
            and ok(y - yd, d.pos_err)
            and ok(psi, d.psi)
            and all(ok(w, d.vel) for w in (u, v, xd_dot, yd_dot))
            and ok(r, d.yaw_rate)
            and ok(xd_ddot, d.acc)
            and ok(yd_ddot, d.acc)
            and bool(t(0) < t(dt) <= t(dt_max))
        )


def compile_api(source_dir: Path = GENERATED, build_dir: Path | None = None) -> Path:
    """Shared library with both precisions of the controller and the API; returns its path."""
    build_dir = Path(build_dir) if build_dir is not None else Path(tempfile.mkdtemp(prefix="uuv_dsmc_api_"))
    return build_shared([Path(source_dir) / n for p in PRECISIONS for n in p.sources], build_dir / "libuuv_dsmc_api.so")
