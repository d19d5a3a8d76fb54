"""The FMU driven through fmpy, an FMI implementation independent of ours: load, instantiate, step, read.

:class:`FmuController` wraps fmpy's :class:`fmpy.fmi2.FMU2Slave` or
:class:`fmpy.fmi3.FMU3Slave` (by the FMU's fmiVersion) behind one set of
methods, keeps the value references by name, collects the FMU's log
messages, and returns each doStep's status instead of hiding warnings (fmpy
raises :class:`fmpy.fmi1.FMICallException` for an error and worse).
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from codegen.fmu_model import MEASUREMENT, REFERENCE

__all__ = ["LogRecord", "FmuController", "INPUTS", "FMI_OK", "FMI_WARNING", "FMI_ERROR"]

INPUTS = tuple(n for n, _, _ in MEASUREMENT + REFERENCE)
# fmi2Status / fmi3Status values (the same numbers in both)
FMI_OK, FMI_WARNING, FMI_DISCARD, FMI_ERROR = 0, 1, 2, 3


@dataclass(frozen=True)
class LogRecord:
    status: int
    category: str
    message: str


class FmuController:
    """One instance of the uuv_dsmc FMU (FMI 2.0 or 3.0), instantiated (not yet initialised) on construction."""

    def __init__(self, fmu: Path, instance_name: str = "ctl", logging_on: bool = False):
        from fmpy import extract, read_model_description

        self.fmu = Path(fmu)
        self.md = read_model_description(str(self.fmu))
        self.fmi = self.md.fmiVersion[0]  # "2" or "3"
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self._dir = extract(str(self.fmu), unzipdir=tempfile.mkdtemp(prefix="uuv_dsmc_fmu_"))
        self.log: list[LogRecord] = []
        kw = dict(
            guid=self.md.guid,
            unzipDirectory=self._dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        if self.fmi == "2":
            self.slave = self._instantiate2(kw, logging_on)
        else:
            self.slave = self._instantiate3(kw, logging_on)
        self._in_vr = [self.vr[n] for n in INPUTS]
        self._tau_vr = [self.vr["tau_u"], self.vr["tau_r"]]

    def _record(self, status: int, category: bytes, message: bytes) -> None:
        self.log.append(LogRecord(int(status), category.decode(), message.decode()))

    def _instantiate2(self, kw: dict[str, Any], logging_on: bool):
        from fmpy.fmi2 import (
            FMU2Slave,
            calloc,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
            free,
        )
        from fmpy.logging import addLoggerProxy

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda _env, _name, status, cat, msg: self._record(status, cat, msg))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(cb))  # formats the FMU's printf-style message before it reaches Python
        self._callbacks = cb  # must outlive the instance: the FMU keeps the function pointers
        slave = FMU2Slave(**kw)
        slave.instantiate(callbacks=cb, loggingOn=logging_on)
        return slave

    def _instantiate3(self, kw: dict[str, Any], logging_on: bool):
        from fmpy.fmi3 import FMU3Slave

        slave = FMU3Slave(**kw)
        slave.instantiate(
            loggingOn=logging_on, logMessage=lambda _env, status, cat, msg: self._record(status, cat, msg)
        )
        return slave

    # -- the calling sequence ------------------------------------------------------------------------

    def initialize(self, start_time: float = 0.0) -> None:
        if self.fmi == "2":
            self.slave.setupExperiment(startTime=start_time)
            self.slave.enterInitializationMode()
        else:
            self.slave.enterInitializationMode(startTime=start_time)
        self.slave.exitInitializationMode()

    def set_inputs(self, meas, ref) -> None:
        """The 12 inputs, measurement (x, y, psi, u, v, r) then reference (xd, yd, ..., yd_ddot)."""
        self.set_real(self._in_vr, [*map(float, meas), *map(float, ref)])

    def do_step(self, t: float, dt: float) -> int:
        """doStep's status (OK or Warning; fmpy raises on Error)."""
        s = self.slave
        if self.fmi == "2":
            return int(s.fmi2DoStep(s.component, t, dt, 1))
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        return int(s.fmi3DoStep(s.component, t, dt, True, *map(ctypes.byref, flags), ctypes.byref(last)))

    def terminate(self) -> None:
        self.slave.terminate()

    def reset(self) -> None:
        self.slave.reset()

    # -- variables -----------------------------------------------------------------------------------

    def tau(self) -> list[float]:
        return self.get_real(self._tau_vr)

    def real(self, *names: str) -> list[float]:
        return self.get_real([self.vr[n] for n in names])

    def integer(self, *names: str) -> list[int]:
        vrs = [self.vr[n] for n in names]
        return self.slave.getInteger(vrs) if self.fmi == "2" else self.slave.getUInt32(vrs)

    def get_real(self, vrs: list[int]) -> list[float]:
        return self.slave.getReal(vrs) if self.fmi == "2" else self.slave.getFloat64(vrs)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        (self.slave.setReal if self.fmi == "2" else self.slave.setFloat64)(vrs, values)

    # -- FMU states ----------------------------------------------------------------------------------

    def get_state(self):
        return self.slave.getFMUstate() if self.fmi == "2" else self.slave.getFMUState()

    def set_state(self, state) -> None:
        (self.slave.setFMUstate if self.fmi == "2" else self.slave.setFMUState)(state)

    def serialize(self, state) -> bytes:
        return (self.slave.serializeFMUstate if self.fmi == "2" else self.slave.serializeFMUState)(state)

    def deserialize(self, blob: bytes):
        return (self.slave.deSerializeFMUstate if self.fmi == "2" else self.slave.deserializeFMUState)(blob)

    def free_state(self, state) -> None:
        (self.slave.freeFMUstate if self.fmi == "2" else self.slave.freeFMUState)(state)

    def close(self) -> None:
        """Free the instance and the library, remove the unzipped folder."""
        try:
            self.slave.freeInstance()
            self.slave.freeLibrary()
        finally:
            shutil.rmtree(self._dir, ignore_errors=True)
