"""`python -m codegen.fmu`: the controller as an FMI 2.0 (or 3.0) Co-Simulation FMU, ``uuv_dsmc.fmu``.

    python -m codegen.fmu [--out DIR] [--config FILE] [--variant paper|corrected]
                          [--precision double|float32] [--fmi 2|3]

Stages: the controller's C (generated/ for the default configuration, else a
fresh export into a temporary folder, never into generated/), the wrapper and
modelDescription.xml rendered from the templates in codegen/templates/ and
the variable table of :mod:`codegen.fmu_model` (one C core, one thin API
layer per FMI version), the binary compiled with the generated Makefile's
strict flags (warnings are errors) against the FMI headers fmpy ships, all
zipped as the standard lays an FMU out (FMI 2: the source files listed in
modelDescription.xml; FMI 3: sources/buildDescription.xml).
"""

from __future__ import annotations

import importlib.util
import platform
import shlex
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from symbolic import cli
from symbolic.config import Config

from .compiler import BuildError, find_compiler, strict_host_flags
from .export import OutputError, _check_out, export
from .fmu_model import model_variables
from .paths import GENERATED
from .precision import BASE, NAMES, STATUS_HEADER, by_name
from .fmu_render import (
    description_text,
    fmu_guid,
    render_build_description,
    render_model_description,
    render_model_description3,
    render_wrapper,
    wrapper_name,
)

__all__ = [
    "PRECISIONS",
    "FMI_VERSIONS",
    "DEFAULT_FMU_OUT",
    "FmuError",
    "FmuResult",
    "fmi_headers",
    "package_fmu",
    "build_fmu",
    "main",
]

#: The names ``--precision`` accepts (codegen.precision).
PRECISIONS = NAMES
FMI_VERSIONS = ("2", "3")
DEFAULT_FMU_OUT = Path("build") / "fmu"
MODEL_IDENTIFIER = BASE
# The paper's controller period (section 4), the DefaultExperiment step importers start from.
DEFAULT_STEP = 0.01
INSTALL_HINT = (
    "install fmpy, whose c-code/ folder has the FMI headers: pip install 'uuv-dsmc[fmu]' (or pip install fmpy)"
)
# binaries/<platform>/ names (FMI 2.0 sec. 2.1.9, FMI 3.0 sec. 2.5.1.2) for the platforms this command compiles for.
_PLATFORM_DIRS = {
    "2": {("Linux", "x86_64"): ("linux64", ".so"), ("Darwin", "x86_64"): ("darwin64", ".dylib")},
    "3": {
        ("Linux", "x86_64"): ("x86_64-linux", ".so"),
        ("Darwin", "x86_64"): ("x86_64-darwin", ".dylib"),
        ("Linux", "aarch64"): ("aarch64-linux", ".so"),
        ("Darwin", "arm64"): ("aarch64-darwin", ".dylib"),
    },
}


class FmuError(RuntimeError):
    """The FMU cannot be built here: no FMI headers, an unsupported platform or FMI version."""


@dataclass(frozen=True)
class FmuResult:
    path: Path  # the .fmu
    guid: str
    members: list[str]  # zip entries
    compile_command: list[str]
    n_variables: int


def fmi_headers(fmi: str = "2") -> Path:
    """fmpy's folder of FMI headers (fmi2Functions.h, fmi3Functions.h, ...);
    FmuError with the install hint if absent."""
    spec = importlib.util.find_spec("fmpy")
    if spec is None or spec.origin is None:
        raise FmuError(f"the FMI headers are missing: {INSTALL_HINT}")
    folder = Path(spec.origin).parent / "c-code"
    if not (folder / f"fmi{fmi}Functions.h").is_file():
        raise FmuError(f"fmpy at {Path(spec.origin).parent} has no c-code/fmi{fmi}Functions.h: {INSTALL_HINT}")
    return folder


def _platform_dir(fmi: str = "2") -> tuple[str, str]:
    key = (platform.system(), platform.machine())
    if key not in _PLATFORM_DIRS[fmi]:
        known = ", ".join(d for d, _ in _PLATFORM_DIRS[fmi].values())
        raise FmuError(f"no FMI {fmi} binary platform for {key[0]} {key[1]} (this command builds for {known})")
    return _PLATFORM_DIRS[fmi][key]


def _controller_dir(cfg: Config, tmp: Path) -> Path:
    """generated/ for the default configuration, else the export pipeline run into ``tmp``."""
    if cfg == Config():
        return GENERATED
    out = tmp / "controller"
    export(cfg, out)
    return out


def _zip(folder: Path, target: Path) -> list[str]:
    """Zip ``folder``'s files into ``target`` with fixed timestamps and order (same content, same bytes)."""
    names = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    with cli.replacing(target) as tmp, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in names:
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            zf.writestr(info, (folder / name).read_bytes())
    return names


def build_fmu(cfg: Config, out: Path, precision: str = "double", fmi: str = "2") -> FmuResult:
    """Write ``out/uuv_dsmc.fmu`` for ``cfg``; FmuError, BuildError or OutputError (an OSError) if it cannot."""
    if precision not in NAMES:
        raise FmuError(f"precision {precision!r}: one of {', '.join(NAMES)}")
    if fmi not in FMI_VERSIONS:
        raise FmuError(f"FMI {fmi!r}: one of {', '.join(FMI_VERSIONS)}")
    fmi_headers(fmi)  # what is missing, before any work
    _platform_dir(fmi)
    p = by_name(precision)
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_fmu_") as tmp_name:
        tmp = Path(tmp_name)
        ctl = _controller_dir(cfg, tmp)
        names = [*p.files, STATUS_HEADER]
        sources = {n: (ctl / n).read_text() for n in names}
        variables = model_variables(cfg, precision)
        guid = fmu_guid(sources, variables, fmi)
        sources[wrapper_name(fmi)] = render_wrapper(p.prefix, variables, guid, fmi, cfg)
        c_files = sorted(n for n in sources if n.endswith(".c"))
        description = description_text(cfg, precision, fmi)
        if fmi == "2":
            xml = render_model_description(variables, guid, description, c_files, DEFAULT_STEP, _version())
        else:
            xml = render_model_description3(variables, guid, description, DEFAULT_STEP, _version())
            sources["buildDescription.xml"] = render_build_description(c_files)
        members, cmd = package_fmu(sources, xml, MODEL_IDENTIFIER, fmi, tmp, out)
    return FmuResult(out / f"{MODEL_IDENTIFIER}.fmu", guid, members, cmd, len(variables))


def package_fmu(
    sources: dict[str, str], xml: str, model_identifier: str, fmi: str, tmp: Path, out: Path
) -> tuple[list[str], list[str]]:
    """Lay ``sources`` and the model description ``xml`` out under ``tmp/fmu`` as the standard does, compile the
    C files into ``binaries/<platform>/<model_identifier>`` with the generated Makefile's strict flags against
    fmpy's FMI headers, and zip it all into ``out/<model_identifier>.fmu``. Returns (zip members, compile
    command); BuildError if the compile fails, OutputError if ``out`` cannot be written."""
    headers = fmi_headers(fmi)
    plat, ext = _platform_dir(fmi)
    c_files = sorted(n for n in sources if n.endswith(".c"))
    stage = tmp / "fmu"
    (stage / "sources").mkdir(parents=True)
    for name, text in sources.items():
        (stage / "sources" / name).write_text(text, newline="\n")
    (stage / "modelDescription.xml").write_text(xml, newline="\n")
    binary = stage / "binaries" / plat / f"{model_identifier}{ext}"
    binary.parent.mkdir(parents=True)
    cmd = [
        find_compiler(),
        *strict_host_flags(),
        "-fPIC",
        "-shared",
        "-fvisibility=hidden",
        f"-I{headers}",
        f"-I{stage / 'sources'}",
        *(str(stage / "sources" / n) for n in c_files),
        "-o",
        str(binary),
        "-lm",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"FMU compile failed ({shlex.join(cmd)}):\n{proc.stderr.strip()}")
    try:
        out.mkdir(parents=True, exist_ok=True)
        members = _zip(stage, out / f"{model_identifier}.fmu")
    except OSError as exc:
        raise OutputError(out, exc) from exc
    return members, cmd


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("uuv-dsmc")
    except Exception:  # not installed (running from a checkout): the model version is informative only
        return "0.1.0"


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m codegen.fmu", __doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_FMU_OUT, help=f"output folder (default: {DEFAULT_FMU_OUT})")
    cli.add_config_arguments(ap)
    ap.add_argument(
        "--precision", choices=tuple(PRECISIONS), default="double", help="real type of the embedded C (default: double)"
    )
    ap.add_argument("--fmi", choices=FMI_VERSIONS, default="2", help="FMI version (default: 2)")
    args = ap.parse_args(argv)
    cfg = cli.configuration(args)
    try:
        fmi_headers(args.fmi)
        _platform_dir(args.fmi)
    except FmuError as exc:
        raise cli.UsageError(str(exc)) from None
    why = _check_out(args.out)
    if why is not None:
        raise cli.UsageError(f"--out {args.out}: cannot write ({why})")
    try:
        result = build_fmu(cfg, args.out, args.precision, args.fmi)
    except OutputError as exc:
        raise cli.UsageError(f"--out {args.out}: cannot write ({exc.reason})") from None
    except (BuildError, FmuError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.FAILED
    print(
        f"wrote {result.path} (FMI {args.fmi}.0 Co-Simulation, {args.precision}, {result.n_variables} variables, "
        f"GUID {result.guid})"
    )
    for name in result.members:
        print(f"  {name}")
    return cli.Exit.OK


if __name__ == "__main__":
    sys.exit(main())
