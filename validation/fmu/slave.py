"""The FMU driven through fmpy, an FMI implementation independent of ours: load, instantiate, step, read.

:class:`FmuController` keeps fmpy's :class:`fmpy.fmi2.FMU2Slave` and the value
references by name, collects the FMU's log messages, and returns each FMI
call's status instead of hiding warnings (fmpy raises
:class:`fmpy.fmi1.FMICallException` for fmi2Error and worse).
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from codegen.fmu_model import MEASUREMENT, REFERENCE

__all__ = ["LogRecord", "FmuController", "INPUTS", "FMI_OK", "FMI_WARNING", "FMI_ERROR"]

INPUTS = tuple(n for n, _, _ in MEASUREMENT + REFERENCE)
# fmi2Status values (fmi2FunctionTypes.h)
FMI_OK, FMI_WARNING, FMI_DISCARD, FMI_ERROR = 0, 1, 2, 3


@dataclass(frozen=True)
class LogRecord:
    status: int
    category: str
    message: str


class FmuController:
    """One instance of the uuv_dsmc FMU, instantiated (not yet initialised) on construction."""

    def __init__(self, fmu: Path, instance_name: str = "ctl", logging_on: bool = False):
        from fmpy import extract, read_model_description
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

        self.fmu = Path(fmu)
        self.md = read_model_description(str(self.fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self._dir = extract(str(self.fmu), unzipdir=tempfile.mkdtemp(prefix="uuv_dsmc_fmu_"))
        self.log: list[LogRecord] = []

        def logger(_env, _name, status, category, message):
            self.log.append(LogRecord(int(status), category.decode(), message.decode()))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(cb))
        self._callbacks = cb  # must outlive the instance: the FMU keeps the function pointers
        self.slave = FMU2Slave(
            guid=self.md.guid, unzipDirectory=self._dir, modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )  # fmt: skip
        self.slave.instantiate(callbacks=cb, loggingOn=logging_on)
        self._in_vr = [self.vr[n] for n in INPUTS]
        self._tau_vr = [self.vr["tau_u"], self.vr["tau_r"]]

    def initialize(self, start_time: float = 0.0) -> None:
        self.slave.setupExperiment(startTime=start_time)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def set_inputs(self, meas, ref) -> None:
        """The 12 inputs, measurement (x, y, psi, u, v, r) then reference (xd, yd, ..., yd_ddot)."""
        self.slave.setReal(self._in_vr, [*map(float, meas), *map(float, ref)])

    def do_step(self, t: float, dt: float) -> int:
        """fmi2DoStep's status (fmi2OK, fmi2Warning; fmpy raises on fmi2Error)."""
        return int(self.slave.fmi2DoStep(self.slave.component, t, dt, 1))

    def tau(self) -> list[float]:
        return self.slave.getReal(self._tau_vr)

    def real(self, *names: str) -> list[float]:
        return self.slave.getReal([self.vr[n] for n in names])

    def integer(self, *names: str) -> list[int]:
        return self.slave.getInteger([self.vr[n] for n in names])

    def close(self) -> None:
        """Free the instance and the library, remove the unzipped folder."""
        try:
            self.slave.freeInstance()
            self.slave.freeLibrary()
        finally:
            shutil.rmtree(self._dir, ignore_errors=True)
