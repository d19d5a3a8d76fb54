"""`python -m validation.vehicle_fmu`: the test vehicle (:mod:`.twin`) as a plant FMU, ``twin_vehicle.fmu``.

    python -m validation.vehicle_fmu [--out DIR] [--fmi 2|3]

The model's CasADi functions (:func:`~.twin.model_functions`, the ones the
Python plant evaluates) through the project's FMU machinery
(:func:`codegen.fmu_plant.build_plant_fmu`): inputs tau_u, tau_r; outputs x,
y, psi, u, v, r, thrust_u, thrust_r; every constant of :class:`~.twin.TwinParams`
and the start x0 ... r0 as fixed parameters. Use it with ``--plant
DIR/twin_vehicle.fmu`` in the campaign, the tuner and ``validation.reproduce``.
"""

from __future__ import annotations

import sys
from dataclasses import fields
from pathlib import Path

from codegen.compiler import BuildError
from codegen.fmu import FMI_VERSIONS, FmuError, FmuResult
from codegen.fmu_plant import PlantModel, PlantVariable, build_plant_fmu
from symbolic import cli

from .twin import H_MAX, STARTS, TwinParams, model_functions

__all__ = ["MODEL_NAME", "DEFAULT_OUT", "twin_model", "build_twin_fmu", "main"]

MODEL_NAME = "twin_vehicle"
DEFAULT_OUT = Path("build") / "fmu"
_TOOL = "python -m validation.vehicle_fmu"
# TwinParams' unit strings -> FMI unit names (codegen/fmu_model.py UNITS)
_UNITS = {
    "kg": "kg",
    "kg m^2": "kg.m2",
    "m": "m",
    "kg m": "kg.m",
    "kg/s": "kg/s",
    "kg/m": "kg/m",
    "kg m/s": "kg.m/s",
    "kg m^2/s": "kg.m2/s",
    "N": "N",
    "s": "s",
    "m/s": "m/s",
    "rad": "rad",
}
_START_UNITS = {"x0": "m", "y0": "m", "psi0": "rad", "u0": "m/s", "v0": "m/s", "r0": "rad/s"}
_OUTPUTS = (
    ("x", "m", "earth-frame x position"),
    ("y", "m", "earth-frame y position"),
    ("psi", "rad", "heading (not wrapped)"),
    ("u", "m/s", "surge velocity over ground (body frame)"),
    ("v", "m/s", "sway velocity over ground (body frame)"),
    ("r", "rad/s", "yaw rate"),
    ("thrust_u", "N", "surge force the two thrusters deliver (saturated, lagged)"),
    ("thrust_r", "N.m", "yaw moment the two thrusters deliver"),
)
DESCRIPTION = (
    "Twin-thruster AUV test vehicle of uuv-dsmc (issue 25), 3-DOF horizontal plane: full mass matrix with "
    "sway-yaw coupling and its Coriolis forces, linear and quadratic damping with cross terms, two "
    "thrusters saturated at +120/-65 N each behind a 0.1 s time constant, a constant ocean current. Not "
    "the controller's model (1). Constants: validation/sim/vehicles/twin.py, docs/plants.md."
)


def twin_model(p: TwinParams | None = None) -> PlantModel:
    """The test vehicle as a :class:`~codegen.fmu_plant.PlantModel` (nominal constants, or ``p``'s)."""
    p = p or TwinParams()
    init, step, output = model_functions(MODEL_NAME)
    params = [
        PlantVariable(
            f.name, _UNITS[f.metadata["unit"]], f"{f.metadata['why']} [{f.metadata['unit']}]", float(getattr(p, f.name))
        )
        for f in fields(TwinParams)
    ]
    params += [PlantVariable(s, _START_UNITS[s], f"start of {s[:-1]} (velocities over ground)") for s in STARTS]
    return PlantModel(
        name=MODEL_NAME,
        description=DESCRIPTION,
        inputs=(
            PlantVariable("tau_u", "N", "commanded surge force (the controller's tau_u), split over the thrusters"),
            PlantVariable("tau_r", "N.m", "commanded yaw moment (the controller's tau_r)"),
        ),
        outputs=tuple(PlantVariable(n, u, d) for n, u, d in _OUTPUTS),
        parameters=tuple(params),
        init=init,
        step=step,
        output=output,
        h_max=H_MAX,
        tool=_TOOL,
    )


def build_twin_fmu(out: Path, fmi: str = "2") -> FmuResult:
    """``out/twin_vehicle.fmu`` (FMI ``fmi``)."""
    return build_plant_fmu(twin_model(), Path(out), fmi)


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.vehicle_fmu", __doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    ap.add_argument("--fmi", choices=FMI_VERSIONS, default="2", help="FMI version (default: 2)")
    args = ap.parse_args(argv)
    if args.out.exists() and not args.out.is_dir():
        ap.error(f"--out {args.out}: is a file, not a folder")
    try:
        result = build_twin_fmu(args.out, args.fmi)
    except FmuError as exc:
        raise cli.UsageError(str(exc)) from None
    except OSError as exc:
        raise cli.UsageError(f"--out {args.out}: cannot write ({exc.strerror or exc})") from None
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.FAILED
    print(
        f"wrote {result.path} (FMI {args.fmi}.0 Co-Simulation plant, {result.n_variables} variables, "
        f"GUID {result.guid})"
    )
    return cli.Exit.OK
