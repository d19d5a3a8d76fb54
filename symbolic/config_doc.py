"""`python -m symbolic.config_doc`: docs/configuration.md, generated from the field metadata of symbolic/config.py.

    python -m symbolic.config_doc [--out FILE]      (without --out: the page on stdout)

Every field's default, unit, allowed range, source and meaning are read from
the dataclasses of :mod:`symbolic.config`, so the page cannot drift from the
code: ``tests/symbolic/test_config_doc.py`` regenerates it and diffs it with
the committed docs/configuration.md. Refresh from the checkout's root with
``python -m symbolic.config_doc --out docs/configuration.md``.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Any

from . import cli
from .config import (
    KINDS,
    MAGNITUDE,
    MAX_FILE_BYTES,
    Config,
    ConfigError,
    ForwardParams,
    Gains,
    Options,
    VehicleParams,
    _sci,
    allowed_range,
    field_kind,
    kind_needs,
    matrix_fields,
)

__all__ = ["REFRESH", "SECTIONS", "configuration_markdown", "main"]

REFRESH = "python -m symbolic.config_doc --out docs/configuration.md"

#: TOML section -> the dataclass it fills, in the order of the page.
SECTIONS: tuple[tuple[str, type], ...] = (
    ("vehicle", VehicleParams),
    ("gains", Gains),
    ("options", Options),
    ("forward", ForwardParams),
)

_COMMANDS = (
    "python -m codegen.export",
    "python -m codegen.fmu",
    "python -m symbolic.prove",
    "python -m validation",
    "python -m validation.reproduce",
    "python -m validation.fmu",
    "python -m validation.tune",
    "python -m validation.tune.floor --tuned TUNED.toml",
)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def _allowed(f: dataclasses.Field) -> str:
    """The allowed range as the validation states it (the same words as its error messages)."""
    if "flag" in f.metadata:
        return "true or false"
    if "choices" in f.metadata:
        return "one of " + ", ".join(f'`"{c}"`' for c in f.metadata["choices"])
    return allowed_range(f).replace(" (hydrodynamic derivatives are negative by convention)", "")


def _kind(f: dataclasses.Field) -> str:
    kind = field_kind(f)
    return "" if kind is None else kind.name


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _section_table(name: str, cls: type) -> list[str]:
    lines = [
        f"## `[{name}]`: {cls.__doc__.strip().splitlines()[0]}",
        "",
        "| field | default | unit | allowed | kind | source | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in dataclasses.fields(cls):
        unit = f.metadata.get("unit", "")
        # A field that may be left out: the expression it then stands for, in the section's fields.
        default = f"`{f.metadata['unset']}`" if "unset" in f.metadata else f"`{_toml_value(f.default)}`"
        row = (f"`{f.name}`", default, unit, _allowed(f), _kind(f), f.metadata["source"], f.metadata["doc"])
        lines.append("| " + " | ".join(_cell(c) for c in row) + " |")
    return lines + [""]


def _defaults_toml() -> list[str]:
    lines = []
    for name, cls in SECTIONS:
        lines.append(f"[{name}]")
        lines += [
            f"# {f.name} = ...  (left out: {f.metadata['unset']})"
            if "unset" in f.metadata
            else f"{f.name} = {_toml_value(f.default)}"
            for f in dataclasses.fields(cls)
        ]
        lines.append("")
    return lines[:-1]


def _example_error(**options: float) -> str:
    """The message a bad value gets, produced by the validation itself."""
    try:
        if options:
            Config(options=Options(**options))
        else:
            Gains(k1=-1.0)
    except ConfigError as exc:
        return str(exc)
    raise AssertionError(f"{options or 'gains.k1 = -1.0'} was accepted")  # pragma: no cover - the range check is broken


#: The example of the page's section on M and D: the shipped test vehicle's (docs/plants.md;
#: D = -[[X_u, 0, 0], [0, Y_v, Y_r], [0, N_v, N_r]] of validation/sim/vehicles/twin.py, its linear damping).
_MATRICES_EXAMPLE = {
    "M": [[205.0, 0.0, 0.0], [0.0, 270.0, 19.0], [0.0, 19.0, 95.0]],
    "D": [[35.0, 0.0, 0.0], [0.0, 110.0, 15.0], [0.0, 12.0, 55.0]],
}


def _vehicle_model_terms() -> list[str]:
    """The section on [vehicle] m11, m22, m33 and the matrices M, D, its examples produced by the validation."""
    fields, notes = matrix_fields(_MATRICES_EXAMPLE)
    v = VehicleParams.from_mapping(fields)
    try:
        VehicleParams.from_mapping({"m11": 205.0, "m22": 270.0, "m33": 95.0, "m": 180.0})
        clash = ""  # pragma: no cover - the exclusion is broken
    except ConfigError as exc:
        clash = str(exc)
    rows = ", ".join(f"[{', '.join(repr(x) for x in r)}]" for r in _MATRICES_EXAMPLE["M"])
    drows = ", ".join(f"[{', '.join(repr(x) for x in r)}]" for r in _MATRICES_EXAMPLE["D"])
    return [
        "## `[vehicle]` in a vehicle model's terms: m11, m22, m33, or the matrices M and D",
        "",
        "Model (1) uses the masses only as m11 = m - X_udot, m22 = m - Y_vdot, m33 = Iz - N_rdot. A vehicle",
        "model that comes as mass and damping matrices can say so directly, in place of the fields above:",
        "",
        "- `m11`, `m22` [kg], `m33` [kg m^2] (each > 0, all three together), in place of `m`, `Iz`, `X_udot`,",
        "  `Y_vdot`, `N_rdot`; giving both is refused with one line naming both sets:",
        "",
        "  ```text",
        f"  {clash}",
        "  ```",
        "",
        "  They are stored as m = min(m11, m22), X_udot = m - m11, Y_vdot = m - m22, Iz = m33, N_rdot = 0 (the",
        "  same model (1): the default's diagonal 215, 265, 80 exports the very C of `generated/`, a test checks it;",
        "  the generated files' header lists the fields of that split).",
        "- `M` and `D`: 3x3 arrays, rows and columns surge, sway, yaw, M the mass matrix (rigid body + added",
        "  mass, diagonal > 0), D the linear damping matrix of M nu_dot + C(nu) nu + D nu = tau (diagonal >= 0).",
        "  M's diagonal gives m11, m22, m33 (so M excludes them and m, Iz, X_udot, Y_vdot, N_rdot), D's gives",
        "  X_u = -D[0][0], Y_v = -D[1][1], N_r = -D[2][2] (excluding those three); the quadratic damping stays",
        "  `X_uu`, `Y_vv`, `N_rr`. Model (1) neglects the off-diagonal terms: the commands print each nonzero",
        "  one as a `warning:` line with its size relative to the diagonal, |A_ij| / sqrt(A_ii A_jj), and go on",
        "  (`validation.campaign` reads the file without them, for now). For the shipped test vehicle",
        "  ([plants.md](plants.md)):",
        "",
        "  ```toml",
        "  [vehicle]",
        f"  M = [{rows}]",
        f"  D = [{drows}]",
        "  ```",
        "",
        f"  gives m11, m22, m33 = {v.m11:g}, {v.m22:g}, {v.m33:g} "
        f"and X_u, Y_v, N_r = {v.X_u:g}, {v.Y_v:g}, {v.N_r:g}, with",
        "",
        "  ```text",
        *(f"  warning: --config FILE.toml: FILE.toml: {n}" for n in notes),
        "  ```",
        "",
        "  Whether the neglected terms matter is a question for the closed loop, not the configuration: run the",
        "  campaign or the tuner against your own model with `--plant` ([plants.md](plants.md)).",
        "",
    ]


def _kinds_table() -> list[str]:
    lines = ["| kind | what it is | what the float32 C needs of it |", "|---|---|---|"]
    return lines + [f"| {k.name} | {_cell(k.doc)} | {_cell(kind_needs(k))} |" for k in KINDS.values()]


def configuration_markdown() -> str:
    """The whole page: how to use a configuration, one table per TOML section, the defaults as a TOML file."""
    lines = [
        "<!-- GENERATED by `python -m symbolic.config_doc` from symbolic/config.py. Do not edit by hand;",
        f"     refresh with `{REFRESH}` (a test diffs it). -->",
        "",
        "# Configuration",
        "",
        "All numbers the model, the law, the generated C and the simulation use live in one",
        "frozen, validated configuration, `symbolic.config.Config`, with four sections:",
        "the vehicle model the controller assumes, its gains, its options and the parameters of",
        "the forward supervisor (used only with `[options] forward = true`). The paper's",
        "values (Xu, Wang & Qiao 2015, section 4) are the defaults. A TOML file overrides",
        "any of them; a key left out keeps its default. The commands that take one (all but the",
        "proof, which checks both law variants, also take `--variant paper|corrected`, overriding",
        "the file's `options.variant`):",
        "",
        "```sh",
        *(f"{c} --config FILE.toml" for c in _COMMANDS),
        "```",
        "",
        "and from Python, `symbolic.config.load_config(path)` (or `Config()` for the defaults,",
        "`cfg.with_options(guards=False)` for a changed copy). The generated C lists the",
        "configuration it was exported from in each file's header.",
        "",
        "A value of the wrong type or outside its range, an unknown key or section is refused",
        "before any work, with the field, the value and the allowed range; the commands exit",
        "with status 2. For example `[gains] k1 = -1.0` gives",
        "",
        "```text",
        _example_error(),
        "```",
        "",
        "A file that cannot be a configuration is refused the same way, with its name: one that",
        f"does not exist or cannot be read, is larger than {MAX_FILE_BYTES // 1024} KiB, is not UTF-8 text, is not",
        "valid TOML, or has a table or an array where a number goes (or a number where a table goes).",
        "",
        "The vehicle parameters are those of model (1), the plant's true ones are these times",
        "1.1 (see [validation.md](validation.md)); hydrodynamic derivatives are negative by",
        "convention, so a positive one is refused.",
        "",
        "## Kinds of number, and what the float32 C needs",
        "",
        "Each number field declares its kind (`kind` in its metadata, column *kind* below); what the",
        "kind asks beyond the field's sign is checked for every field of that kind:",
        "",
        *_kinds_table(),
        "",
        "Every real of the kinds coefficient, gain and limit is baked into the generated C as a constant,",
        "in the float32 file as a float. So is what CasADi folds from two of them: m11 = m - X_udot",
        "(m22, m33 alike), their reciprocals, vp_min^2, 1/boundary_layer, gamma2/m33, m33/m22. With",
        f"every magnitude in [{_sci(MAGNITUDE[0])}, {_sci(MAGNITUDE[1])}] each of those is a normal float "
        "(within [5e-37, 2e36];",
        "float32's normal range is [1.2e-38, 3.4e38]): none is flushed to 0 or to a subnormal, none",
        "overflows, which the Makefile's -Werror refuses (`floating constant exceeds range of 'float'`).",
        "A value outside is refused, e.g. `[options] tau_u_max = 1e39`:",
        "",
        "```text",
        _example_error(tau_u_max=1e39),
        "```",
        "",
        "`tests/codegen/test_config_builds.py` draws configurations over these ranges, exports them and",
        "builds both precisions with the generated Makefile. The window is what the build needs, not a",
        "statement about vehicles: a configuration inside it builds, which does not make it a good one.",
        "",
    ]
    for name, cls in SECTIONS:
        lines += _section_table(name, cls)
    lines += [
        "## Every default, as a TOML file",
        "",
        "A complete configuration file with the defaults above, to copy and edit:",
        "",
        "```toml",
        *_defaults_toml(),
        "```",
        "",
    ]
    lines += _vehicle_model_terms()  # after the defaults' file, the page's first TOML block
    return "\n".join(lines)


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m symbolic.config_doc", __doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="write the page here (default: print it)")
    args = ap.parse_args(argv)
    text = configuration_markdown()
    if args.out is None:
        sys.stdout.write(text)
        return cli.Exit.OK
    if not args.out.parent.is_dir():
        ap.error(f"--out {args.out}: folder {args.out.parent} does not exist")
    try:
        cli.write_text(args.out, text, newline="\n")
    except OSError as exc:
        raise cli.UsageError(f"--out {args.out}: cannot write ({exc.strerror or exc})") from None
    print(f"wrote {args.out}")
    return cli.Exit.OK


if __name__ == "__main__":
    sys.exit(main())
