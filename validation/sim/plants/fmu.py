"""A plant FMU (FMI 2.0 or 3.0 Co-Simulation) as the campaign loop's external plant, stepped from C.

The contract a plant FMU meets, checked by :func:`check_fmu` on its model
description (read and schema-validated by fmpy) before anything runs:

* inputs ``tau_u`` [N], ``tau_r`` [N m] (Real / Float64);
* outputs ``x``, ``y`` [m], ``psi`` [rad], ``u``, ``v`` [m/s], ``r`` [rad/s], the
  pose and the body velocity over ground;
* parameters ``x0``, ``y0``, ``psi0``, ``u0``, ``v0``, ``r0``, the start of a run;
* a binary for this platform (``binaries/linux64/<modelIdentifier>.so``, FMI 3:
  ``binaries/x86_64-linux/``);
* optionally outputs ``thrust_u`` [N], ``thrust_r`` [N m] (what the actuators
  delivered, for the logs) and any other Real / Float64 parameters: those are
  its exposed parameters (:mod:`.protocol` says which draws set which).

A worker unpacks the FMU's bytes (they travel with the runs, :mod:`.ref`) into
its cache under their hash, builds the driver ``csrc/fmu_plant.c`` once
(cached by its source), which dlopens the binary and calls fmiXDoStep from C,
and hands the loop the driver's reset and step (:class:`FmuPlant`).
"""

from __future__ import annotations

import ctypes
import platform
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from validation.host.build import HOST_FLAGS, build_shared

from ..cache import atomic_dir, cache_root, digest
from ..campaign_loop import PLANT_RESET, PLANT_STEP, PlantInterface
from ..closed_loop import CSRC
from .protocol import PlantError

__all__ = ["INPUTS", "OUTPUTS", "STARTS", "THRUST", "FmuInfo", "check_fmu", "FmuPlant", "open_fmu_plant"]

INPUTS = ("tau_u", "tau_r")
OUTPUTS = ("x", "y", "psi", "u", "v", "r")
STARTS = ("x0", "y0", "psi0", "u0", "v0", "r0")
THRUST = ("thrust_u", "thrust_r")
_REAL = ("Real", "Float64")
_CONTRACT = (
    "a plant FMU has inputs tau_u, tau_r; outputs x, y, psi, u, v, r; parameters x0, y0, psi0, u0, v0, r0 "
    "(docs/plants.md)"
)
# binaries/<platform>/ of this machine, per FMI version (FMI 2.0 sec. 2.1.9, FMI 3.0 sec. 2.5.1.2)
_PLATFORMS = {
    "2": {("Linux", "x86_64"): "linux64", ("Darwin", "x86_64"): "darwin64"},
    "3": {
        ("Linux", "x86_64"): "x86_64-linux",
        ("Linux", "aarch64"): "aarch64-linux",
        ("Darwin", "x86_64"): "x86_64-darwin",
        ("Darwin", "arm64"): "aarch64-darwin",
    },
}
_SUFFIX = {"Linux": ".so", "Darwin": ".dylib"}


@dataclass(frozen=True)
class FmuInfo:
    """What :func:`check_fmu` read: FMI major version, model identifier, GUID / instantiation token, the binary's
    path in the zip, the value references of the contract's variables, the exposed parameters (name, nominal,
    value reference) and whether thrust is reported."""

    fmi: str
    model_identifier: str
    token: str
    binary: str
    vr_inputs: tuple[int, ...]
    vr_outputs: tuple[int, ...]
    vr_starts: tuple[int, ...]
    vr_thrust: tuple[int, ...] | None
    exposed: tuple[tuple[str, float, int], ...]

    @property
    def parameters(self) -> tuple[tuple[str, float], ...]:
        return tuple((n, v) for n, v, _ in self.exposed)

    @property
    def thrust(self) -> bool:
        return self.vr_thrust is not None


def _fmpy() -> Any:
    try:
        import fmpy  # noqa: F401
        from fmpy import read_model_description
        from fmpy.model_description import ValidationError
    except ImportError:
        raise PlantError("a plant FMU needs fmpy: pip install 'uuv-dsmc[fmu]' (or pip install fmpy)") from None
    return read_model_description, ValidationError


def check_fmu(path: Path, where: str) -> FmuInfo:
    """The plant contract's variables of the FMU at ``path``; PlantError, one line naming ``where`` and what is
    missing or wrong, for anything else (no file, no zip, an invalid model description, a missing variable)."""
    read_model_description, ValidationError = _fmpy()
    path = Path(path)
    if not path.is_file():
        raise PlantError(f"{where}: no such file")
    if not zipfile.is_zipfile(path):
        raise PlantError(f"{where}: not an FMU (not a zip archive)")
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    if "modelDescription.xml" not in names:
        raise PlantError(f"{where}: not an FMU (no modelDescription.xml in the archive)")
    try:
        md = read_model_description(str(path), validate=True)
    except ValidationError as exc:
        first = exc.problems[0] if getattr(exc, "problems", None) else str(exc)
        raise PlantError(f"{where}: invalid modelDescription.xml: {' '.join(str(first).split())}") from None
    except Exception as exc:  # broken XML and the like: fmpy's own message
        raise PlantError(f"{where}: cannot read modelDescription.xml: {' '.join(str(exc).split())}") from None
    fmi = md.fmiVersion.split(".")[0]
    if fmi not in ("2", "3") or not md.fmiVersion.startswith(("2.0", "3.0")):
        raise PlantError(f"{where}: FMI {md.fmiVersion}: a plant FMU is FMI 2.0 or 3.0 Co-Simulation")
    if md.coSimulation is None:
        raise PlantError(f"{where}: no CoSimulation element (a Model Exchange FMU only): a plant FMU is Co-Simulation")
    by_name = {v.name: v for v in md.modelVariables}

    def need(name: str, causality: str, what: str) -> int:
        v = by_name.get(name)
        if v is None:
            raise PlantError(f"{where}: lacks {what} {name} ({_CONTRACT})")
        if v.causality != causality or v.type not in _REAL:
            article = "an" if v.causality[0] in "aeiou" else "a"
            raise PlantError(
                f"{where}: {name} is {article} {v.causality} of type {v.type}; it must be a Real (FMI 3: "
                f"Float64) {causality} ({_CONTRACT})"
            )
        return int(v.valueReference)

    vr_in = tuple(need(n, "input", "input") for n in INPUTS)
    vr_out = tuple(need(n, "output", "output") for n in OUTPUTS)
    vr_start = tuple(need(n, "parameter", "parameter") for n in STARTS)
    if all(n in by_name for n in THRUST):
        vr_thrust: tuple[int, ...] | None = tuple(need(n, "output", "output") for n in THRUST)
    else:
        vr_thrust = None
    exposed = []
    for v in md.modelVariables:
        if (
            v.causality == "parameter"
            and v.type in _REAL
            and v.name not in STARTS
            and v.variability in ("fixed", "tunable")
        ):
            try:
                nominal = float(v.start)
            except (TypeError, ValueError):
                raise PlantError(f"{where}: parameter {v.name} has no numeric start value") from None
            exposed.append((v.name, nominal, int(v.valueReference)))
    key = (platform.system(), platform.machine())
    folder = _PLATFORMS[fmi].get(key)
    if folder is None:
        raise PlantError(f"{where}: no FMI {fmi} binary platform for {key[0]} {key[1]} here")
    binary = f"binaries/{folder}/{md.coSimulation.modelIdentifier}{_SUFFIX.get(key[0], '.so')}"
    if binary not in names:
        raise PlantError(
            f"{where}: lacks {binary} (a binary for this platform; a source-only FMU must be compiled first)"
        )
    return FmuInfo(
        fmi, md.coSimulation.modelIdentifier, md.guid or "", binary, vr_in, vr_out, vr_start, vr_thrust, tuple(exposed)
    )


# --- the driver: csrc/fmu_plant.c, built once per process into the cache ------------------------------------

_DRIVER: dict[str, ctypes.CDLL] = {}


def _fmi_headers() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("fmpy")
    if spec is None or spec.origin is None:
        raise PlantError("a plant FMU needs fmpy (its FMI headers): pip install 'uuv-dsmc[fmu]'")
    return Path(spec.origin).parent / "c-code"


def driver(cache_dir: Path | None = None) -> ctypes.CDLL:
    """The compiled driver (``csrc/fmu_plant.c`` against fmpy's FMI headers), from the cache or built into it."""
    root = cache_root(cache_dir)
    if str(root) in _DRIVER:
        return _DRIVER[str(root)]
    src = CSRC / "fmu_plant.c"
    headers = _fmi_headers()
    hdr = sorted(headers.glob("fmi[23]*.h"))
    folder = atomic_dir(
        root / f"fmudriver-{digest(' '.join(HOST_FLAGS).encode(), src.read_bytes(), *(h.read_bytes() for h in hdr))}",
        lambda d: build_shared([src], d / "libuuv_fmu_plant.so", (f"-I{headers}", "-ldl")),
    )
    lib = ctypes.CDLL(str(folder / "libuuv_fmu_plant.so"))
    u = ctypes.POINTER(ctypes.c_uint)
    lib.uuv_fmu_plant_open.argtypes = [
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_char_p,
        u,
        u,
        u,
        u,
        ctypes.c_char_p,
        ctypes.c_int,
    ]
    lib.uuv_fmu_plant_open.restype = ctypes.c_void_p
    lib.uuv_fmu_plant_set_parameters.argtypes = [ctypes.c_void_p, ctypes.c_int, u, ctypes.POINTER(ctypes.c_double)]
    lib.uuv_fmu_plant_set_parameters.restype = ctypes.c_int
    lib.uuv_fmu_plant_error.argtypes = [ctypes.c_void_p]
    lib.uuv_fmu_plant_error.restype = ctypes.c_char_p
    lib.uuv_fmu_plant_close.argtypes = [ctypes.c_void_p]
    lib.uuv_fmu_plant_close.restype = None
    _DRIVER[str(root)] = lib
    return lib


#: The FMU's own file inside its unpacked folder (what check_fmu reads again on the worker).
_SOURCE = "source.fmu"


def _unpacked(data: bytes, sha: str, root: Path) -> Path:
    """The FMU's files under ``root/fmu-<hash>`` (and the FMU itself as ``source.fmu``): unpacked once,
    whole or absent."""

    def fill(d: Path) -> None:
        import io

        (d / _SOURCE).write_bytes(data)
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            zf.extractall(d)
        for p in (d / "binaries").rglob("*"):
            if p.is_file():
                p.chmod(0o755)

    return atomic_dir(root / f"fmu-{sha[:16]}", fill)


def _uints(values: tuple[int, ...]) -> Any:
    return (ctypes.c_uint * len(values))(*values)


class FmuPlant:
    """One instance of a plant FMU behind the loop's :class:`PlantInterface` (one thread at a time)."""

    def __init__(self, name: str, data: bytes, sha: str, cache_dir: Path | None = None):
        folder = _unpacked(data, sha, cache_root(cache_dir))
        try:
            self.info = check_fmu(folder / _SOURCE, f"plant FMU {name}")
        except PlantError as exc:  # checked on the client already: here only a damaged cache or transfer
            raise RuntimeError(str(exc)) from None
        self.name = name
        self._lib = driver(cache_dir)
        resources = (folder / "resources").resolve()
        location = resources.as_uri() if self.info.fmi == "2" else str(resources) + "/"
        err = ctypes.create_string_buffer(512)
        i = self.info
        self._handle = self._lib.uuv_fmu_plant_open(
            str(folder / i.binary).encode(),
            int(i.fmi),
            i.token.encode(),
            location.encode(),
            _uints(i.vr_inputs),
            _uints(i.vr_outputs),
            _uints(i.vr_starts),
            None if i.vr_thrust is None else _uints(i.vr_thrust),
            err,
            len(err),
        )
        if not self._handle:
            raise RuntimeError(f"plant FMU {name}: {err.value.decode(errors='replace')}")
        fn = lambda sym: ctypes.cast(getattr(self._lib, sym), ctypes.c_void_p).value  # noqa: E731
        self.interface = PlantInterface(
            self._handle, PLANT_RESET(fn("uuv_fmu_plant_reset")), PLANT_STEP(fn("uuv_fmu_plant_step"))
        )
        self._by_name = {n: vr for n, _, vr in self.info.exposed}

    def configure(self, values: Mapping[str, float]) -> None:
        """The exposed parameters' values from the next run on (names of :attr:`FmuInfo.exposed`)."""
        vrs = [self._by_name[n] for n in values]
        arr = (ctypes.c_double * len(vrs))(*[float(v) for v in values.values()])
        if self._lib.uuv_fmu_plant_set_parameters(self._handle, len(vrs), _uints(tuple(vrs)), arr) != 0:
            raise RuntimeError(f"plant FMU {self.name}: {self.error()}")

    def error(self) -> str:
        return self._lib.uuv_fmu_plant_error(self._handle).decode(errors="replace")

    def failure(self) -> RuntimeError:
        """The exception for a run the FMU failed (its last logged message)."""
        return RuntimeError(f"plant FMU {self.name}: {self.error() or 'its reset or step failed'}")

    def close(self) -> None:
        if self._handle:
            self._lib.uuv_fmu_plant_close(self._handle)
            self._handle = None

    def __del__(self) -> None:  # pragma: no cover - at interpreter exit
        try:
            self.close()
        except Exception:
            pass


def open_fmu_plant(name: str, data: bytes, sha: str, cache_dir: Path | None = None) -> FmuPlant:
    """A new :class:`FmuPlant` of the FMU ``data`` (its SHA-256 ``sha``), unpacked and driven from this process."""
    return FmuPlant(name, data, sha, cache_dir)
