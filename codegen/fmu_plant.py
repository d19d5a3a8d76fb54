"""A plant as an FMI 2.0 / 3.0 Co-Simulation FMU, from CasADi functions: the FMU machinery of :mod:`codegen.fmu`
around another model part.

The caller (a layer above codegen: the test vehicle's :mod:`validation.sim.vehicles.build`) hands in a
:class:`PlantModel`: three CasADi functions over a state ``x``, the inputs ``u`` and the parameters ``p``

* ``init(p) -> x``: the state when initialization ends (the start is among the parameters);
* ``step(x, u, p, h) -> x_next``: one internal step of length ``h`` with ``u`` held;
* ``output(x, p) -> y``: the outputs;

and the names, units and descriptions of ``u``, ``y`` and ``p``. CasADi emits the three into C, the wrapper is
rendered from the same templates as the controller's (``fmu_core.c.in`` and ``fmu_plant.c.in`` under the FMI
version's layer), and the binary is compiled with the generated Makefile's strict flags. ``doStep(t, h)`` takes
``ceil(h / h_max)`` internal steps of equal length. Parameters have variability fixed (set before
``exitInitializationMode``), outputs are calculated at initialization (listed as initial unknowns).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from string import Template

import casadi as ca

from .fmu import DEFAULT_STEP, FMI_VERSIONS, FmuError, FmuResult, _platform_dir, _version, fmi_headers, package_fmu
from .fmu_model import UNITS, Var
from .rewrite.frame import drop_version_declaration, drop_version_function, replace_banner, silence_unused_parameters
from .fmu_render import (
    TEMPLATES,
    FmuIdentity,
    ModelPart,
    fmu_guid,
    render_build_description,
    render_model_description,
    render_model_description3,
    render_model_wrapper,
    value_references,
    wrapper_name,
)

__all__ = ["PlantVariable", "PlantModel", "plant_variables", "build_plant_fmu"]


@dataclass(frozen=True)
class PlantVariable:
    """One input, output or parameter: its name, FMI unit (:data:`codegen.fmu_model.UNITS`, None: none), what it is,
    and (parameters, inputs) its start value."""

    name: str
    unit: str | None
    description: str
    start: float = 0.0


@dataclass(frozen=True)
class PlantModel:
    """A plant for :func:`build_plant_fmu` (the module docstring)."""

    name: str  # modelName and modelIdentifier (a C identifier)
    description: str
    inputs: tuple[PlantVariable, ...]
    outputs: tuple[PlantVariable, ...]
    parameters: tuple[PlantVariable, ...]
    init: ca.Function
    step: ca.Function
    output: ca.Function
    h_max: float  # [s] longest internal step
    tool: str  # the command that builds it, named in the model description and the wrapper's banner
    default_step: float = DEFAULT_STEP

    def __post_init__(self) -> None:
        nx = self.init.nnz_out(0)
        checks = [
            (self.name.isidentifier(), f"name {self.name!r} must be a C identifier"),
            (self.init.n_in() == 1 and self.init.nnz_in(0) == len(self.parameters), "init(p) takes the parameters"),
            (
                self.step.n_in() == 4
                and self.step.nnz_in(0) == nx
                and self.step.nnz_in(1) == len(self.inputs)
                and self.step.nnz_in(2) == len(self.parameters)
                and self.step.nnz_in(3) == 1
                and self.step.nnz_out(0) == nx,
                "step(x, u, p, h) -> x_next with x of init's size",
            ),
            (
                self.output.n_in() == 2
                and self.output.nnz_in(0) == nx
                and self.output.nnz_in(1) == len(self.parameters)
                and self.output.nnz_out(0) == len(self.outputs),
                "output(x, p) -> y, one entry per output",
            ),
            (self.h_max > 0, "h_max must be positive"),
        ]
        for ok, why in checks:
            if not ok:
                raise ValueError(f"plant model {self.name}: {why}")
        for v in (*self.inputs, *self.outputs, *self.parameters):
            if v.unit is not None and v.unit not in UNITS:
                raise ValueError(
                    f"plant model {self.name}: {v.name}'s unit {v.unit!r} is not in codegen/fmu_model.py UNITS"
                )


def plant_variables(model: PlantModel) -> list[Var]:
    """The FMU's variables: inputs, outputs (calculated), parameters (fixed), the internal step count."""
    v = [Var(i.name, "Real", "input", "continuous", i.description, i.start, i.unit) for i in model.inputs]
    v += [
        Var(o.name, "Real", "output", "continuous", o.description, 0.0, o.unit, init="calculated")
        for o in model.outputs
    ]
    v += [Var(p.name, "Real", "parameter", "fixed", p.description, p.start, p.unit) for p in model.parameters]
    v.append(
        Var(
            "state.steps",
            "Integer",
            "local",
            "discrete",
            "internal RK4 steps taken since initialization",
            0,
            None,
            "STEPS",
        )
    )
    return v


def _identity(model: PlantModel) -> FmuIdentity:
    return FmuIdentity(model.name, f"uuv-dsmc {model.tool}", "steps after which the state is no longer finite")


def _part(model: PlantModel, variables: list[Var]) -> ModelPart:
    refs = value_references(variables)
    first = {c: next(r for v, r in zip(variables, refs) if v.causality == c) for c in ("output", "parameter")}
    nx = model.init.nnz_out(0)
    sub = {
        "about": f"the plant {model.name}",
        "init": model.init.name(),
        "step": model.step.name(),
        "output": model.output.name(),
        "n_state": str(nx),
        "n_param": str(len(model.parameters)),
        "n_out": str(len(model.outputs)),
        "vr_out0": str(first["output"]),
        "vr_par0": str(first["parameter"]),
        "h_max": repr(float(model.h_max)),
    }
    behaviour = (
        f" * A plant: each fmi2DoStep(t, h) integrates {model.name} over [t, t + h] with the inputs set before\n"
        f" * it held, in ceil(h / {model.h_max:g} s) steps of {model.step.name()} (CasADi-emitted); the outputs are\n"
        " * the state at t + h. Parameters are fixed: set them before fmi2ExitInitializationMode, which\n"
        f" * computes the state ({model.init.name()}) and the outputs. A non-finite state returns fmi2Warning."
    )
    summary = (
        f"ceil(h / {model.h_max:g} s) internal steps of {model.step.name()} per\n"
        " * fmi3DoStep; parameters fixed, set before fmi3ExitInitializationMode"
    )
    return ModelPart(
        includes=f'#include "{model.name}_model.h"',
        state=f"    double x[{nx}];",
        code=Template((TEMPLATES / "fmu_plant.c.in").read_text()).substitute(sub),
        source="fmu_plant.c.in",
        about=f"The plant {model.name} ({model.description.split('.')[0]})",
        behaviour=behaviour,
        summary=summary,
    )


def _model_c(model: PlantModel, folder: Path) -> dict[str, str]:
    """``<name>_model.c``/``.h``: the three functions as CasADi emits them, through the export's frame passes
    (:mod:`codegen.rewrite.frame`: no CasADi version named, unused parameters cast to void for ``-Wextra``)."""
    cg = ca.CodeGenerator(f"{model.name}_model.c", {"with_header": True, "casadi_int": "int"})
    for fn in (model.init, model.step, model.output):
        cg.add(fn)
    cg.generate(str(folder) + "/")
    c, h = f"{model.name}_model.c", f"{model.name}_model.h"
    names = ", ".join(fn.name() for fn in (model.init, model.step, model.output))
    banner = lambda n: f"/* {n}: GENERATED by `{model.tool}` (CasADi) from the model's functions {names}. */"  # noqa: E731
    return {
        c: replace_banner(silence_unused_parameters(drop_version_function((folder / c).read_text())), banner(c)),
        h: drop_version_declaration(replace_banner((folder / h).read_text(), banner(h))),
    }


def build_plant_fmu(model: PlantModel, out: Path, fmi: str = "2") -> FmuResult:
    """Write ``out/<name>.fmu``; FmuError (no headers, platform),
    BuildError (compile) or OutputError, an OSError (out)."""
    if fmi not in FMI_VERSIONS:
        raise FmuError(f"FMI {fmi!r}: one of {', '.join(FMI_VERSIONS)}")
    fmi_headers(fmi)  # what is missing, before any work
    _platform_dir(fmi)
    identity = _identity(model)
    with tempfile.TemporaryDirectory(prefix=f"{model.name}_fmu_") as tmp_name:
        tmp = Path(tmp_name)
        (tmp / "emit").mkdir()
        sources = _model_c(model, tmp / "emit")
        variables = plant_variables(model)
        guid = fmu_guid(sources, variables, fmi)
        sources[wrapper_name(fmi)] = render_model_wrapper(_part(model, variables), variables, guid, fmi, model.tool)
        c_files = sorted(n for n in sources if n.endswith(".c"))
        if fmi == "2":
            xml = render_model_description(
                variables, guid, model.description, c_files, model.default_step, _version(), identity
            )
        else:
            xml = render_model_description3(
                variables, guid, model.description, model.default_step, _version(), identity
            )
            sources["buildDescription.xml"] = render_build_description(c_files, model.name)
        members, cmd = package_fmu(sources, xml, model.name, fmi, tmp, Path(out))
    return FmuResult(out / f"{model.name}.fmu", guid, members, cmd, len(variables))
