"""The public Python API of the compiled controller: build it from a configuration, ``reset``, ``step``.

    from validation.controller import Controller

    ctl = Controller.build("vehicle.toml", precision="float32")   # or a Config, or None: the paper's
    tau, status = ctl.step((x, y, psi, u, v, r), (xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot), dt)
    tau.tau_u, tau.tau_r, status.names, ctl.state["F1_hat"]

This is the supported way to drive the generated C from a Python simulator
(docs/python_api.md has a worked example with an external plant). It calls
the very ``*_ctl_init`` / ``*_ctl_step`` firmware calls, compiled from the
configuration's export (the one ``python -m codegen.export --config`` writes;
the committed generated/ for the default configuration) into a shared library
kept in a cache folder named by a hash of the C and the compiler, so a second
build of the same configuration loads it without compiling. Under it lies the
internal ctypes layer :mod:`validation.host.api`, which mirrors the header's
structs; this module only converts and checks what a caller passes.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

from codegen.export import source_folder
from codegen.paths import GENERATED
from codegen.precision import NAMES, PRECISIONS, STATUS_HEADER, by_name
from codegen.status import ERROR_MASK, EVERY_BIT
from symbolic import cli
from symbolic.config import Config, ConfigError, load_config
from symbolic.signals import ETA, NU, REF, controller_state
from validation.host.api import CompiledApi, compile_api
from validation.host.build import HOST_FLAGS, BuildError, find_compiler
from validation.sim.cache import atomic_dir, digest

__all__ = ["Controller", "Tau", "Status", "MEASUREMENT", "REFERENCE", "default_cache_dir", "ConfigError", "BuildError"]

#: The measurement's fields, in the order of a sequence: eta = (x, y, psi) [m, m, rad],
#: nu = (u, v, r) [m/s, m/s, rad/s].
MEASUREMENT = ETA + NU
#: The reference's fields: position [m], velocity [m/s] and acceleration [m/s^2] of the reference point.
REFERENCE = REF
#: The shared library's name in a cache folder (both precisions, as validation.host.api.compile_api builds it).
_LIBRARY = "libuuv_dsmc_api.so"


class Tau(NamedTuple):
    """The step's output: surge force [N] and yaw moment [N m] (the last accepted ones after a refused step)."""

    tau_u: float
    tau_r: float


class Status(NamedTuple):
    """The step's status word: ``bits`` as ctl_step returns it, ``names`` the bits set (uuv_dsmc_status.h without
    the ``UUV_DSMC_`` prefix, in bit order: ERR_INPUT, ERR_NUMERIC, SINGULAR_GUARD, YAW_GAIN_LOW, REVERSE,
    SATURATED, and APPROACH where options.forward); ``()`` is OK."""

    bits: int
    names: tuple[str, ...]

    @property
    def error(self) -> bool:
        """The step was refused (ERR_INPUT: an input outside the header's domain; ERR_NUMERIC): the state is
        untouched and tau is the last accepted one."""
        return bool(self.bits & ERROR_MASK)


def default_cache_dir() -> Path:
    """Where :meth:`Controller.build` keeps its libraries: ``$XDG_CACHE_HOME/uuv-dsmc/controller``, else
    ``~/.cache/uuv-dsmc/controller``."""
    base = os.environ.get("XDG_CACHE_HOME")
    return (Path(base) if base else Path.home() / ".cache") / "uuv-dsmc" / "controller"


def _config(config: Config | Path | str | None) -> Config:
    if config is None or isinstance(config, Config):
        return config or Config()
    if isinstance(config, (str, os.PathLike)):
        notes: list[str] = []
        try:
            cfg = load_config(Path(config), notes=notes)
        except ConfigError as exc:
            raise ConfigError(f"config: {exc}") from None
        for note in notes:  # what of the file model (1) neglects: a Python caller gets it as a warning
            warnings.warn(f"config {note}", UserWarning, stacklevel=3)
        return cfg
    raise ValueError(
        f"config: a symbolic.config.Config, the path of a TOML configuration or None, got {type(config).__name__}"
    )


def _compiler_identity() -> bytes:
    """The compiler's path and its ``--version`` line: a new compiler is a new library."""
    cc = find_compiler()
    try:
        version = subprocess.run([cc, "--version"], check=False, capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        version = ""
    return f"{cc}\n{version.splitlines()[0] if version else ''}".encode()


def _library(cfg: Config, cache_dir: Path) -> Path:
    """The shared library of ``cfg``'s C from the cache, compiled into it first if it is not there."""
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_export_") as tmp:
        try:
            src = source_folder(cfg, GENERATED, GENERATED, Path(tmp))
        except cli.UsageError as exc:
            raise OSError(str(exc)) from None
        files = sorted({name for p in PRECISIONS for name in p.files} | {STATUS_HEADER})
        key = digest(
            " ".join(HOST_FLAGS).encode(),
            _compiler_identity(),
            *(name.encode() + b"\0" + (src / name).read_bytes() for name in files),
        )
        folder = atomic_dir(cache_dir / f"controller-{key}", lambda d: compile_api(src, d))
    return folder / _LIBRARY


def _values(what: str, names: tuple[str, ...], given: Any) -> list[float]:
    """``given`` (a sequence in the order of ``names`` or a mapping by name) as floats; ValueError naming ``what``."""
    need = f"{len(names)} numbers ({', '.join(names)})"
    if isinstance(given, Mapping):
        missing = [n for n in names if n not in given]
        unknown = [str(k) for k in given if k not in names]
        if missing or unknown:
            why = "; ".join(
                s
                for s in (missing and f"missing {', '.join(missing)}", unknown and f"unknown {', '.join(unknown)}")
                if s
            )
            raise ValueError(f"{what}: {why} (a mapping needs exactly {', '.join(names)})")
        seq = [given[n] for n in names]
    elif isinstance(given, (str, bytes)) or not hasattr(given, "__len__") or not hasattr(given, "__getitem__"):
        raise ValueError(f"{what}: {need} as a sequence or a mapping by name, got {type(given).__name__}")
    else:
        if len(given) != len(names):
            raise ValueError(f"{what}: {need}, got {len(given)} values")
        seq = [given[i] for i in range(len(names))]
    out = []
    for name, v in zip(names, seq):
        try:
            out.append(float(v))
        except (TypeError, ValueError):
            raise ValueError(f"{what}: {name} must be a real number, got {v!r}") from None
    return out


class Controller:
    """One compiled controller of one configuration and precision; its state lives in this object.

    Build it with :meth:`build`. :meth:`step` is one ``ctl_step`` of the C API:
    inputs outside the header's domain (NaN, Inf, |x - xd| too large, dt not in
    (0, DT_MAX], ...) are refused by the C with ERR_INPUT, not by Python.
    """

    def __init__(self, api: CompiledApi, config: Config, library: Path):
        self._api = api
        self.config = config
        self.precision: str = api.precision.name
        self.library = library
        self._names = controller_state(config)

    @classmethod
    def build(
        cls, config: Config | Path | str | None = None, precision: str = "double", cache_dir: Path | str | None = None
    ) -> Controller:
        """The controller of ``config`` (a Config, a TOML file as ``--config`` reads it, None: the paper's) in
        ``precision`` ('double' or 'float32'), compiled into ``cache_dir`` (default :func:`default_cache_dir`)
        unless the same C was compiled there before. A bad argument is a ValueError (a ConfigError for the
        configuration) naming it; a missing or failing compiler a BuildError with its message."""
        if precision not in NAMES:
            raise ValueError(f"precision: one of {', '.join(map(repr, NAMES))}, got {precision!r}")
        cfg = _config(config)
        root = default_cache_dir() if cache_dir is None else Path(cache_dir)
        library = _library(cfg, root)
        return cls(CompiledApi(library, by_name(precision), cfg), cfg, library)

    def reset(self) -> None:
        """``ctl_init``: the state at its start (estimates and tau zero, the step count 0)."""
        self._api.reset()

    def step(self, measurement: Any, reference: Any, dt: float) -> tuple[Tau, Status]:
        """One control period: ``measurement`` = (x, y, psi, u, v, r), ``reference`` = (xd, yd, xd_dot, yd_dot,
        xd_ddot, yd_ddot), each a sequence in that order or a mapping by those names, ``dt`` [s] the period
        since the last step. Returns tau to apply until the next step and the status."""
        meas = _values("measurement", MEASUREMENT, measurement)
        ref = _values("reference", REFERENCE, reference)
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise ValueError(f"dt: must be a real number [s], got {dt!r}") from None
        res = self._api.step(meas[:3], meas[3:], ref, dt)
        bits = res.status
        return Tau(float(res.tau[0]), float(res.tau[1])), Status(
            bits, tuple(b.name for b in EVERY_BIT if bits & b.value)
        )

    @property
    def state(self) -> dict[str, float]:
        """The controller state by name (symbolic.signals.controller_state: tau_u, tau_r, F1_hat, F2_hat,
        F3_hat, then what options.forward and options.delay_steps add), a copy."""
        return dict(zip(self._names, map(float, self._api.ctrl)))

    @property
    def steps(self) -> int:
        """Steps accepted since the last reset."""
        return int(self._api.state.steps)

    def __repr__(self) -> str:
        return f"Controller(precision={self.precision!r}, library={str(self.library)!r})"
