"""Vehicle parameters, controller gains and options: the one typed, validated configuration.

Every number the model, the law, the generated C and the simulation use comes
from a :class:`Config`. Defaults are the values of section 4 of Xu, Wang & Qiao
(2015); each field carries its unit, its source and its allowed range, and a
bad value is rejected with an error naming all three. ``load_config`` reads the
same structure from a TOML file with the sections ``[vehicle]``, ``[gains]``,
``[options]`` and ``[forward]`` (the supervisor of ``options.forward``).
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "ConfigError",
    "VehicleParams",
    "Gains",
    "Options",
    "ForwardParams",
    "Config",
    "load_config",
    "VARIANTS",
    "SWITCHING",
    "Kind",
    "KINDS",
    "MAGNITUDE",
    "FLT32_MIN",
    "FLT32_MAX",
    "MAX_FILE_BYTES",
    "field_kind",
    "kind_needs",
    "allowed_range",
    "float32_problem",
    "DELAY_STEPS_MAX",
    "integer_statement",
    "MATRICES",
    "matrix_fields",
]

PAPER = "Xu, Wang & Qiao (2015), sec. 4"
PETTERSEN = "Xu, Wang & Qiao (2015), sec. 4, after Pettersen"
GAMMA = "uuv-dsmc; 1 is the paper's (23), (31), (43), cf. Ioannou & Sun (1996) sec. 4.3"
#: Why the projection bounds are what they are: far above what the estimates reach in the paper's six reproduce
#: runs (docs/adaptation.md measures the peaks), and what the actuators or the physics bound the lumped terms by.
F_BOUND = (
    "uuv-dsmc projection; far above the estimates' peaks in the paper's six runs (docs/adaptation.md); physical: {why}"
)

VARIANTS = ("paper", "corrected")
#: Largest options.delay_steps (docs/delay.md, "The maximum"): 1 s of latency at dt 0.1 s; each
#: period costs ~380 Cortex-M4F cycles (N = 10: ctl_step 5.0x N = 0's) and ~1.3 KB of unrolled
#: code, and beyond 1 s the nominal model's prediction error nears the latency it removes.
DELAY_STEPS_MAX = 10
SWITCHING = ("sign", "sat", "tanh")


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


# Signs, by name: (predicate, human-readable statement). The predicates compare exactly, also
# for Python integers beyond the range of a double (a 400-digit TOML integer).
_RANGES = {
    "positive": (lambda x: x > 0, "> 0"),
    "nonpositive": (lambda x: x <= 0, "<= 0 (hydrodynamic derivatives are negative by convention)"),
    "nonnegative": (lambda x: x >= 0, ">= 0"),
    # A lower actuator limit: ctl_init's 0 must lie in [lower, upper] (the upper one is > 0), so lower < upper too.
    "lower_limit": (
        lambda x: x <= 0,
        "<= 0 (so that [options.tau_u_min, options.tau_u_max] holds ctl_init's tau_u = 0)",
    ),
    "unit_open": (lambda x: 0 < x < 1, "in (0, 1)"),
    "acute": (lambda x: 0 < x < math.pi / 2, "in (0, pi/2)"),
}

#: float32's least positive normal number and its largest finite one.
FLT32_MIN = 2.0**-126
FLT32_MAX = float.fromhex("0x1.fffffep+127")

#: Magnitudes a nonzero real baked into the float32 C may have. The C holds each such value as a
#: float32 constant and, folded by CasADi, constants made of at most two of them: m11 = m - X_udot
#: (m22, m33 alike), their reciprocals, vp_min^2 (the vp flag's threshold), 1/boundary_layer,
#: gamma2/m33 and m33/m22. With every value's magnitude in [1e-18, 1e18] each of those lies in
#: [5e-37, 2e36] (m33/m22 at 1e-18/2e18 and 2e18/1e-18), inside float32's normal range
#: [1.2e-38, 3.4e38] with a factor 20 to spare at both ends: none rounds to 0 or to a subnormal,
#: none overflows (GCC's "floating constant exceeds range of 'float'" under the Makefile's -Werror).
#: tests/codegen/test_config_builds.py exports configurations drawn over these ranges, reads every
#: constant of the float32 C and builds both precisions with the Makefile.
MAGNITUDE = (1e-18, 1e18)


@dataclass(frozen=True)
class Kind:
    """What a number field is, and so what it must be beyond its sign: a real the float32 C holds, or an integer.

    A field declares its kind in its metadata (``kind``); the validation and
    docs/configuration.md read what follows from it here, so a new field of a
    known kind is checked for what the float32 build needs by its declaration alone.
    """

    name: str
    doc: str
    integer: bool = False
    #: A real the float32 C bakes in as a constant: finite, and 0 (where the sign allows) or of a
    #: magnitude in MAGNITUDE, checked by Config (a VehicleParams alone also describes the simulated
    #: plant, in double, whose campaign factors may take it beyond).
    float32: bool = True


KINDS = {
    "coefficient": Kind("coefficient", "a parameter of the vehicle model (1)"),
    "gain": Kind("gain", "a gain or rate of the law"),
    "limit": Kind(
        "limit", "a bound, floor, threshold, width or time constant the law clamps to, compares with or divides by"
    ),
    "count": Kind(
        "count", "a whole number (of steps, of items) within the field's bounds", integer=True, float32=False
    ),
}


def _sci(x: float) -> str:
    """1e-18, 1e18: a power of ten as the messages and the docs write it."""
    return f"{x:.0e}".replace("e+", "e")


def kind_needs(kind: Kind) -> str:
    """What the float32 build needs of a field of this kind, in words (docs/configuration.md)."""
    if kind.integer:
        return "an integer within the field's bounds (not a float32 constant)"
    if not kind.float32:
        return "finite (not baked into the float32 C)"
    lo, hi = _sci(MAGNITUDE[0]), _sci(MAGNITUDE[1])
    return (
        f"finite; 0 (where its sign allows) or a magnitude in [{lo}, {hi}], so that it and the constants "
        "made of it are normal floats"
    )


def _num(
    default: float | None,
    unit: str,
    source: str,
    allowed: str,
    doc: str,
    kind: str = "coefficient",
    unset: str | None = None,
) -> Any:
    """A real field: its sign (a key of _RANGES) and its kind (a key of KINDS) give its allowed range.

    ``unset``: the field may be left out (default None), and this says, as a TOML expression over the
    section's fields (``"-tau_u_max"``), what it then stands for; the section resolves it (Options.tau_u_lo).
    """
    meta = {"unit": unit, "source": source, "range": allowed, "doc": doc, "kind": kind}
    if unset is not None:
        meta["unset"] = unset
    return field(default=default, metadata=meta)


def _int(default: int, counts: str, source: str, lo: int, hi: int, doc: str, kind: str = "count") -> Any:
    """An integer field in [lo, hi] counting ``counts`` (range "integer"; unit "1": a count is dimensionless)."""
    meta = {
        "unit": "1",
        "counts": counts,
        "source": source,
        "range": "integer",
        "bounds": (lo, hi),
        "doc": doc,
        "kind": kind,
    }
    return field(default=default, metadata=meta)


def _flag(default: bool, doc: str) -> Any:
    return field(default=default, metadata={"flag": True, "doc": doc, "source": "uuv-dsmc option"})


def _choice(default: str, choices: tuple[str, ...], doc: str) -> Any:
    return field(default=default, metadata={"choices": choices, "doc": doc, "source": "uuv-dsmc option"})


def integer_statement(f: Any) -> str:
    """'an integer in [lo, hi] (what it counts)': an integer field's allowed values as its error message states them."""
    lo, hi = f.metadata["bounds"]
    return f"an integer in [{lo}, {hi}] ({f.metadata['counts']})"


def _checked_integer(where: str, value: Any, f: Any) -> int:
    """``value`` as an int in the field's bounds; an integral float (2.0, as a TOML writer of floats gives) counts."""
    lo, hi = f.metadata["bounds"]
    statement = integer_statement(f)
    shown = f"{where} = {_shown(value)}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{shown}: must be {statement}, got {_type_name(value)}")
    if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
        raise ConfigError(f"{shown}: must be {statement}, got a non-integer number")
    if not lo <= value <= hi:
        raise ConfigError(f"{shown}: must be {statement}")
    return int(value)


def field_kind(f: dataclasses.Field) -> Kind | None:
    """The kind of a number field (None for a flag or a choice)."""
    if "flag" in f.metadata or "choices" in f.metadata:
        return None
    return KINDS[f.metadata.get("kind", "coefficient")]


def allowed_range(f: dataclasses.Field) -> str:
    """A number field's allowed values in words: its sign and, for a float32 real, its magnitudes."""
    kind = field_kind(f)
    if kind is None:
        raise ValueError(f"{f.name} is not a number field")
    if kind.integer:
        return integer_statement(f)
    sign = f.metadata["range"]
    statement, note = _RANGES[sign][1], ""
    if (cut := statement.find(" (")) >= 0 and statement[cut + 2 : cut + 3].isalpha():  # an explanation, not "(0, 1)"
        statement, note = statement[:cut], statement[cut:]
    if not kind.float32:
        return statement + note
    lo, hi = _sci(MAGNITUDE[0]), _sci(MAGNITUDE[1])
    window = {
        "positive": f"in [{lo}, {hi}]",
        "nonpositive": f"0 or in [-{hi}, -{lo}]",
        "nonnegative": f"0 or in [{lo}, {hi}]",
        "lower_limit": f"0 or in [-{hi}, -{lo}]",
    }.get(sign, f"at least {lo}")  # an interval within (0, 1e18]
    return f"{statement}, {window}{note}"


def _shown(value: Any) -> str:
    """A value as a message shows it: its repr, a long integer by its digits, a table or an array by its kind."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, (datetime.date, datetime.time)):  # TOML dates and times (datetime is a date)
        return value.isoformat()
    if isinstance(value, int) and not isinstance(value, bool) and len(str(abs(value))) > 20:
        text = str(value)
        return f"{text[:6]}...{text[-3:]} (an integer of {len(text.lstrip('-'))} digits)"
    return repr(value)


def _type_name(value: Any) -> str:
    return {dict: "a table", list: "an array"}.get(type(value), type(value).__name__)


def _checked_number(where: str, value: Any, f: dataclasses.Field) -> int | float:
    """The value of number field ``f`` as stored (int or float), or ConfigError with the allowed range and unit.

    What the sign and the type ask; the float32 magnitudes are Config's check (:func:`float32_problem`).
    """
    if field_kind(f).integer:
        return _checked_integer(where, value, f)
    unit, allowed = f.metadata["unit"], allowed_range(f)
    shown = f"{where} = {_shown(value)}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{shown}: must be a real number {allowed} [{unit}], got {_type_name(value)}")
    if isinstance(value, float) and not math.isfinite(value):  # TOML's nan, inf, or a literal beyond 1.8e308
        raise ConfigError(f"{shown}: must be a finite number {allowed} [{unit}]")
    if not -sys.float_info.max <= value <= sys.float_info.max:  # an integer beyond a double (exact comparison)
        raise ConfigError(f"{shown}: must be {allowed} [{unit}]; it is beyond the range of a double")
    if not _RANGES[f.metadata["range"]][0](value):
        raise ConfigError(f"{shown}: must be {allowed} [{unit}]")
    return float(value)


def float32_problem(where: str, value: float, f: dataclasses.Field) -> str | None:
    """Why a number field's value cannot go into the float32 C (None if it can): a magnitude outside MAGNITUDE."""
    kind = field_kind(f)
    if kind is None or kind.integer or not kind.float32 or value == 0:
        return None
    lo, hi = MAGNITUDE
    if lo <= abs(value) <= hi:
        return None
    return (
        f"{where} = {value!r}: must be {allowed_range(f)} [{f.metadata['unit']}] (the float32 C holds it and "
        "constants made of it, normal floats only within these magnitudes)"
    )


class _Validated:
    """Checks every field on construction; a frozen dataclass mixin."""

    _section: str = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            where = f"{self._section}.{f.name}"
            if "flag" in f.metadata:
                if not isinstance(value, bool):
                    raise ConfigError(f"{where} = {_shown(value)}: must be true or false, got {_type_name(value)}")
                continue
            if "choices" in f.metadata:
                if not isinstance(value, str) or value not in f.metadata["choices"]:
                    raise ConfigError(
                        f"{where} = {_shown(value)}: must be one of {', '.join(map(repr, f.metadata['choices']))}"
                    )
                continue
            if value is None and "unset" in f.metadata:  # left out: stands for its "unset" expression
                continue
            # Store reals as floats, so that equal configurations print and hash alike.
            object.__setattr__(self, f.name, _checked_number(where, value, f))

    def float32_problems(self) -> list[str]:
        """Every field whose value the float32 C cannot hold (:func:`float32_problem`), one line each."""
        out = []
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            problem = None if value is None else float32_problem(f"{self._section}.{f.name}", value, f)
            if problem is not None:
                out.append(problem)
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> Any:
        if not isinstance(data, Mapping):
            raise ConfigError(f"[{cls._section}] must be a table, got {_type_name(data)}")
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(data) - names)
        if unknown:
            raise ConfigError(
                f"[{cls._section}] has unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(names))}"
            )
        return cls(**data)

    def describe(self) -> list[tuple[str, Any, str, str]]:
        """(name, value, unit, source) per real-valued field, for reports and generated headers.

        Integer fields (options.delay_steps) are not listed: the generated
        headers and the FMU's description list the real numbers baked into
        the law, and a header naming delay_steps belongs with the code that
        emits the predictor. A field left out that may be (options.tau_u_min)
        is not listed either: its value is that of the fields it stands for.
        """
        return [
            (f.name, getattr(self, f.name), f.metadata.get("unit", ""), f.metadata["source"])
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if "unit" in f.metadata and "bounds" not in f.metadata and getattr(self, f.name) is not None
        ]


@dataclass(frozen=True)
class VehicleParams(_Validated):
    """Rigid-body and hydrodynamic parameters of model (1), horizontal plane."""

    _section = "vehicle"
    m: float = _num(185.0, "kg", PETTERSEN, "positive", "vehicle mass", kind="coefficient")
    Iz: float = _num(50.0, "kg m^2", PETTERSEN, "positive", "yaw moment of inertia", kind="coefficient")
    X_udot: float = _num(-30.0, "kg", PETTERSEN, "nonpositive", "surge added mass derivative", kind="coefficient")
    Y_vdot: float = _num(-80.0, "kg", PETTERSEN, "nonpositive", "sway added mass derivative", kind="coefficient")
    N_rdot: float = _num(-30.0, "kg m^2", PETTERSEN, "nonpositive", "yaw added inertia derivative", kind="coefficient")
    X_u: float = _num(-70.0, "kg/s", PETTERSEN, "nonpositive", "linear surge damping", kind="coefficient")
    X_uu: float = _num(-100.0, "kg/m", PETTERSEN, "nonpositive", "quadratic surge damping X_u|u|", kind="coefficient")
    Y_v: float = _num(-100.0, "kg/s", PETTERSEN, "nonpositive", "linear sway damping", kind="coefficient")
    Y_vv: float = _num(-200.0, "kg/m", PETTERSEN, "nonpositive", "quadratic sway damping Y_v|v|", kind="coefficient")
    N_r: float = _num(-50.0, "kg m^2/s", PETTERSEN, "nonpositive", "linear yaw damping", kind="coefficient")
    N_rr: float = _num(-100.0, "kg m^2", PETTERSEN, "nonpositive", "quadratic yaw damping N_r|r|", kind="coefficient")

    @property
    def m11(self) -> float:
        """m11 = m - X_udot [kg]."""
        return self.m - self.X_udot

    @property
    def m22(self) -> float:
        """m22 = m - Y_vdot [kg]."""
        return self.m - self.Y_vdot

    @property
    def m33(self) -> float:
        """m33 = Iz - N_rdot [kg m^2]."""
        return self.Iz - self.N_rdot

    def scaled(self, factor: float) -> "VehicleParams":
        """Every mass and damping coefficient times ``factor`` (the paper's plant uses 1.1)."""
        return VehicleParams(**{f.name: getattr(self, f.name) * factor for f in dataclasses.fields(self)})

    @classmethod
    def from_diagonal(cls, m11: Any, m22: Any, m33: Any, **damping: Any) -> VehicleParams:
        """Model (1)'s parameters from its diagonal masses m11, m22 [kg], m33 [kg m^2] (rigid body + added mass).

        Model (1) uses the masses only as m11 = m - X_udot, m22 = m - Y_vdot,
        m33 = Iz - N_rdot, so any split with the signs of the fields is the same
        model; this one is m = min(m11, m22), X_udot = m - m11, Y_vdot = m - m22
        (one of them 0), Iz = m33, N_rdot = 0. The three are given back exactly
        (m - X_udot is m11 itself where the difference is exact, i.e. for m22, m11
        within a factor 2 of each other; else within one rounding of a double).
        ``damping``: the other fields (X_u, ..., N_rr), defaults where left out.
        """
        vals = {
            n: _checked_number(f"{cls._section}.{n}", v, _DIAGONAL[n])
            for n, v in (("m11", m11), ("m22", m22), ("m33", m33))
        }
        m = min(vals["m11"], vals["m22"])
        return cls(m=m, X_udot=m - vals["m11"], Y_vdot=m - vals["m22"], Iz=vals["m33"], N_rdot=0.0, **damping)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> VehicleParams:
        """[vehicle] as model (1)'s fields, or with m11, m22, m33 in place of m, Iz, X_udot, Y_vdot, N_rdot,
        or with the 3x3 matrices M and D (:func:`matrix_fields`) in place of the masses and the linear damping."""
        if isinstance(data, Mapping) and set(MATRICES) & set(data):
            data = matrix_fields(data)[0]
        if not isinstance(data, Mapping) or not set(_DIAGONAL) & set(data):
            return super().from_mapping(data)
        split = [n for n in _SPLIT if n in data]
        if split:
            raise ConfigError(
                f"[vehicle] gives {', '.join(n for n in _DIAGONAL if n in data)} and {', '.join(split)}: give either "
                f"the diagonal masses {', '.join(_DIAGONAL)} or the mass and added masses {', '.join(_SPLIT)}, not both"
            )
        missing = [n for n in _DIAGONAL if n not in data]
        if missing:
            raise ConfigError(
                f"[vehicle] gives {', '.join(n for n in _DIAGONAL if n in data)} without "
                f"{', '.join(missing)}: the diagonal masses m11, m22, m33 go together"
            )
        rest = {k: v for k, v in data.items() if k not in _DIAGONAL}
        names = {f.name for f in dataclasses.fields(cls)} - set(_SPLIT)
        unknown = sorted(set(rest) - names)
        if unknown:
            raise ConfigError(
                f"[vehicle] has unknown key(s) {', '.join(unknown)}; allowed with m11, m22, m33: "
                f"{', '.join(sorted(names))}"
            )
        return cls.from_diagonal(data["m11"], data["m22"], data["m33"], **rest)


#: [vehicle]'s alternative to m, Iz and the added masses: model (1)'s diagonal masses (VehicleParams.from_diagonal).
_DIAGONAL = {
    "m11": field(metadata={"unit": "kg", "range": "positive", "kind": "coefficient"}),
    "m22": field(metadata={"unit": "kg", "range": "positive", "kind": "coefficient"}),
    "m33": field(metadata={"unit": "kg m^2", "range": "positive", "kind": "coefficient"}),
}
#: The fields m11, m22, m33 replace.
_SPLIT = ("m", "Iz", "X_udot", "Y_vdot", "N_rdot")
#: [vehicle]'s 3x3 horizontal-plane matrices (surge, sway, yaw): name -> (what, the fields its diagonal gives, their
#: signs from the diagonal, the fields it replaces, the units of its rows/columns' entries).
MATRICES = {
    "M": ("mass matrix, rigid body + added mass", ("m11", "m22", "m33"), 1.0, _SPLIT + ("m11", "m22", "m33")),
    "D": (
        "linear damping matrix of M nu_dot + C(nu) nu + D nu = tau",
        ("X_u", "Y_v", "N_r"),
        -1.0,
        ("X_u", "Y_v", "N_r"),
    ),
}
_MATRIX_UNITS = {
    "M": (("kg", "kg", "kg m"), ("kg", "kg", "kg m"), ("kg m", "kg m", "kg m^2")),
    "D": (("kg/s", "kg/s", "kg m/s"), ("kg/s", "kg/s", "kg m/s"), ("kg m/s", "kg m/s", "kg m^2/s")),
}
_AXES = ("surge", "sway", "yaw")


def _matrix(name: str, value: Any) -> list[list[float]]:
    """[vehicle] M or D as a 3x3 list of floats, or ConfigError naming the entry."""
    shape = f"a 3x3 array of numbers, rows and columns {', '.join(_AXES)}"
    if not (isinstance(value, list) and len(value) == 3 and all(isinstance(r, list) and len(r) == 3 for r in value)):
        raise ConfigError(f"vehicle.{name} = {_shown(value)}: must be {shape}")
    out = []
    for i, row in enumerate(value):
        cells = []
        for j, x in enumerate(row):
            where, unit = f"vehicle.{name}[{i}][{j}]", _MATRIX_UNITS[name][i][j]
            if i == j:  # what model (1) keeps: its sign checked here, its magnitude as the field it gives
                sign = "positive" if name == "M" else "nonnegative"
                cells.append(
                    _checked_number(where, x, field(metadata={"unit": unit, "range": sign, "kind": "coefficient"}))
                )
            elif (
                isinstance(x, bool)
                or not isinstance(x, (int, float))
                or not math.isfinite(x)
                or abs(x) > sys.float_info.max
            ):
                raise ConfigError(f"{where} = {_shown(x)}: must be a finite real number [{unit}] (neglected, but read)")
            else:
                cells.append(float(x))
        out.append(cells)
    return out


def matrix_fields(data: Mapping[str, Any]) -> tuple[dict[str, Any], list[str]]:
    """[vehicle] with its matrices M, D replaced by the fields of model (1) their diagonals give; and the notes.

    Model (1) is diagonal: M gives m11, m22, m33 (VehicleParams.from_diagonal), D the linear damping X_u = -D[0][0],
    Y_v = -D[1][1], N_r = -D[2][2] (the quadratic terms stay X_uu, Y_vv, N_rr). The off-diagonal entries the model
    neglects come back as notes, one per nonzero entry, with its size relative to the diagonal,
    |A_ij| / sqrt(A_ii A_jj) (dimensionless; 1 would make the matrix singular for a symmetric A).
    """
    out, notes = dict(data), []
    for name, (what, gives, sign, replaces) in MATRICES.items():
        if name not in data:
            continue
        clash = [k for k in replaces if k in data]
        if clash:
            raise ConfigError(
                f"[vehicle] gives {name} and {', '.join(clash)}: {name} (the {what}) gives "
                f"{', '.join(gives)}; give one or the other, not both"
            )
        a = _matrix(name, out.pop(name))
        for k, key in enumerate(gives):
            out[key] = sign * a[k][k] if a[k][k] != 0 else 0.0
        for i in range(3):
            for j in range(3):
                if i != j and a[i][j] != 0:
                    scale = math.sqrt(a[i][i] * a[j][j])
                    rel = f"{abs(a[i][j]) / scale:.3g}" if scale > 0 else "inf"
                    notes.append(
                        f"vehicle.{name}[{i}][{j}] = {a[i][j]!r} {_MATRIX_UNITS[name][i][j]} ({_AXES[i]}-"
                        f"{_AXES[j]}) neglected by model (1): {rel} of sqrt({name}[{i}][{i}] {name}[{j}][{j}])"
                    )
    return out, notes


@dataclass(frozen=True)
class Gains(_Validated):
    """Controller gains of laws (8), (9), (15), (21), (26), (35), (41)."""

    _section = "gains"
    k1: float = _num(1.7, "1/s", PAPER, "positive", "surge virtual-control gain, eq. (8)", kind="gain")
    k2: float = _num(1.0, "1/s", PAPER, "positive", "sway virtual-control gain, eq. (9)", kind="gain")
    k3: float = _num(0.1, "1/s", PAPER, "positive", "virtual-velocity error gain, eq. (26)", kind="gain")
    c1: float = _num(0.8, "1/s", PAPER, "positive", "surge sliding surface slope, eq. (15)", kind="gain")
    c2: float = _num(1.3, "1/s", PAPER, "positive", "yaw sliding surface slope, eq. (35)", kind="gain")
    ks1: float = _num(0.5, "N/s", PAPER, "positive", "surge switching gain, eq. (21)", kind="gain")
    ks2: float = _num(0.5, "N m/s", PAPER, "positive", "yaw switching gain, eq. (41)", kind="gain")
    ws1: float = _num(1.0, "kg/s^2", PAPER, "positive", "surge proportional reaching gain, eq. (21)", kind="gain")
    ws2: float = _num(1.0, "kg m^2/s^2", PAPER, "positive", "yaw proportional reaching gain, eq. (41)", kind="gain")
    gamma1: float = _num(
        1.0,
        "N/m",
        GAMMA,
        "positive",
        "adaptation gain of F1: F1_hat_dot = gamma1 (ue + c1 S1), eq. (23); V2 holds (F1 - F1_hat)^2/(2 gamma1)",
        kind="gain",
    )
    gamma2: float = _num(
        1.0,
        "N/m",
        GAMMA,
        "positive",
        "adaptation gain of F2: F2_hat_dot = gamma2 alpha_ve, eq. (31) (+ vp cos(psi_e) S2 'corrected')",
        kind="gain",
    )
    gamma3: float = _num(
        1.0,
        "N m/rad",
        GAMMA,
        "positive",
        "adaptation gain of F3: F3_hat_dot = gamma3 (re + c2 S2), eq. (43)",
        kind="gain",
    )


@dataclass(frozen=True)
class Options(_Validated):
    """Choices the paper leaves open (spec section 5)."""

    _section = "options"
    variant: str = _choice(
        "paper",
        VARIANTS,
        "F2 adaptive law: 'paper' F2_hat_dot = alpha_ve (31); "
        "'corrected' adds vp cos(psi_e) S2, cancelling the certainty-equivalence residual of Q2_dot",
    )
    switching: str = _choice("sign", SWITCHING, "switching function in (21), (41): sgn(S), sat(S/phi) or tanh(S/phi)")
    boundary_layer: float = _num(
        0.1,
        "same as S",
        "uuv-dsmc option",
        "positive",
        "phi of sat/tanh switching; unused with 'sign'",
        kind="limit",
    )
    guards: bool = _flag(
        True,
        "apply the guards below (singularity floors, actuator limits with anti-windup); "
        "off only for the proof, which concerns the region where they are inactive",
    )
    vp_min: float = _num(
        0.05,
        "m/s",
        "uuv-dsmc guard",
        "positive",
        "floor of the reference speed vp used in divisions (Assumption 1 asks vp >= vp_min > 0)",
        kind="limit",
    )
    rd_den_min: float = _num(
        0.05,
        "m/s",
        "uuv-dsmc guard",
        "positive",
        "floor of |vp cos(psi_e)|, the divisor of rd (26), keeping its sign",
        kind="limit",
    )
    tau_u_max: float = _num(
        2000.0, "N", "uuv-dsmc guard", "positive", "surge force limit |tau_u| <= tau_u_max", kind="limit"
    )
    tau_u_min: float | None = _num(
        None,
        "N",
        "uuv-dsmc guard",
        "lower_limit",
        "astern surge force limit, tau_u_min <= tau_u <= tau_u_max; left out: -tau_u_max (symmetric). For thrusters "
        "weaker astern (+239 N ahead, -133 N astern). At most 0, as the box of the controller state must hold "
        "ctl_init's tau_u = 0; 0 itself is allowed, for a vehicle that cannot reverse (the clamp, the anti-windup "
        "and SATURATED then act at tau_u = 0: where the law asks to brake, SATURATED reports the shortfall)",
        kind="limit",
        unset="-tau_u_max",
    )
    tau_r_max: float = _num(
        1000.0, "N m", "uuv-dsmc guard", "positive", "yaw torque limit |tau_r| <= tau_r_max", kind="limit"
    )
    projection: bool = _flag(
        True,
        "project each F_i_hat onto [-F_i_hat_max, F_i_hat_max]: its rate is zeroed at a bound where it points "
        "outward, and the Euler step clamps it into the interval (with guards on)",
    )
    F1_hat_max: float = _num(
        2000.0,
        "N",
        F_BOUND.format(
            why="tracking holds tau_u = -F1 (13), so |F1| > tau_u_max (2000 N) cannot be tracked",
        ),
        "positive",
        "projection bound of F1_hat (assumed |F1| <= F1_hat_max)",
        kind="limit",
    )
    F2_hat_max: float = _num(
        1000.0,
        "N",
        F_BOUND.format(
            why="|F2| <= m11 |u r| + d22 |v| + |tau_w2| = 645 + 300 + 31 N at |u| = 3 m/s, "
            "|r| = 1 rad/s, |v| = 1 m/s and (45) with |lambda| <= 2",
        ),
        "positive",
        "projection bound of F2_hat (assumed |F2| <= F2_hat_max)",
        kind="limit",
    )
    F3_hat_max: float = _num(
        1000.0,
        "N m",
        F_BOUND.format(
            why="tracking holds tau_r = -F3 (33), so |F3| > tau_r_max (1000 N m) cannot be tracked",
        ),
        "positive",
        "projection bound of F3_hat (assumed |F3| <= F3_hat_max)",
        kind="limit",
    )
    dt_max: float = _num(
        1.0, "s", "uuv-dsmc C API", "positive", "largest controller period the C API accepts", kind="limit"
    )
    yaw_gain_min: float = _num(
        0.1,
        "1",
        "uuv-dsmc status",
        "positive",
        "status threshold: effective yaw input gain (1 - d rd/d r) below this is reported as low",
        kind="limit",
    )
    delay_steps: int = _int(
        0,
        "control periods",
        "uuv-dsmc delay compensation (issue 23)",
        0,
        DELAY_STEPS_MAX,
        "measurement delay to compensate, in control periods (a count): the controller keeps the last N "
        "(tau_u, tau_r, dt) it applied and predicts the measured eta, nu over them with model (1) before "
        "the law (symbolic.predictor); 0 = off",
    )
    forward: bool = _flag(
        False,
        "forward tracking (docs/forward.md): a supervisor approaches the trajectory bow first by line-of-sight "
        "guidance and hands over to the paper's law inside the region of [forward]; false: the paper's law exactly",
    )

    @property
    def tau_u_lo(self) -> float:
        """The lower surge force limit [N]: tau_u_min, or -tau_u_max where it is left out."""
        return -self.tau_u_max if self.tau_u_min is None else self.tau_u_min

    @property
    def tau_u_symmetric(self) -> bool:
        """True where the surge limits are +-tau_u_max (tau_u_min left out): the law's lines of a symmetric clamp."""
        return self.tau_u_min is None


FORWARD = "uuv-dsmc forward supervisor, docs/forward.md"
LOS = "Breivik & Fossen (2005); Fossen (2021) sec. 12.4; uuv-dsmc, docs/forward.md"


@dataclass(frozen=True)
class ForwardParams(_Validated):
    """Supervisor of options.forward: the approach law and the regions where the paper's law takes over.

    Used only where ``options.forward`` is true. The handover region (approach ->
    track) lies strictly inside the region the law may keep (track -> approach
    when left): psi_on < psi_off and e_on < e_off, the hysteresis. psi_off < pi/2
    keeps the paper's law away from its singular divisor vp cos(psi_e) of (26).
    """

    _section = "forward"
    psi_on: float = _num(
        0.6,
        "rad",
        FORWARD,
        "acute",
        "handover to the paper's law needs |psi_e| <= psi_on (heading off the course)",
        kind="limit",
    )
    psi_off: float = _num(
        1.2,
        "rad",
        FORWARD,
        "acute",
        "back to approach where |psi_e| > psi_off; > psi_on, and < pi/2 so (26) is never used near its singularity",
        kind="limit",
    )
    e_on: float = _num(2.0, "m", FORWARD, "positive", "handover needs e = |(x - xd, y - yd)| <= e_on", kind="limit")
    e_off: float = _num(8.0, "m", FORWARD, "positive", "back to approach where e > e_off (> e_on)", kind="limit")
    lead_on: float = _num(
        0.5,
        "m",
        FORWARD,
        "nonnegative",
        "handover needs the vehicle at most lead_on ahead of the reference point along its course "
        "(further ahead, (8) would command reverse surge)",
        kind="limit",
    )
    speed_on: float = _num(
        0.03,
        "m/s",
        FORWARD,
        "positive",
        "handover needs the speed U = sgn(u) |(u, v)| within speed_on of vp (the approach's integral action then "
        "holds the lumped F1 at the speed the paper's law will track with)",
        kind="limit",
    )
    lookahead: float = _num(
        10.0,
        "m",
        LOS,
        "positive",
        "line-of-sight lookahead Delta: desired course psi_d + atan(-cross/Delta)",
        kind="limit",
    )
    turn_rate: float = _num(
        0.5,
        "rad/s",
        FORWARD,
        "positive",
        "approach yaw rate gain: commanded rate = feedforward - turn_rate sin(chi), -turn_rate sgn(sin chi) beyond "
        "+-pi/2 (chi: heading minus line-of-sight course)",
        kind="gain",
    )
    speed_margin: float = _num(
        0.7,
        "1",
        FORWARD,
        "unit_open",
        "approach surge speed vp (1 - speed_margin along/sqrt(speed_scale^2 + along^2)): between "
        "(1 -+ speed_margin) vp, forward always",
        kind="gain",
    )
    speed_scale: float = _num(
        5.0, "m", FORWARD, "positive", "along-track distance over which the approach speed adapts", kind="limit"
    )
    k_u: float = _num(
        0.5,
        "1/s",
        FORWARD,
        "positive",
        "approach speed loop gain: tau_u -> m11 k_u (u_a - U) - F1_approach, U = sgn(u) |(u, v)|",
        kind="gain",
    )
    k_r: float = _num(
        2.0,
        "1/s",
        FORWARD,
        "positive",
        "approach yaw rate loop gain: tau_r -> m33 k_r (r_a - r) - (m11 - m22) u v - F3_approach",
        kind="gain",
    )
    ki_u: float = _num(
        0.1,
        "1/s^2",
        FORWARD,
        "positive",
        "approach speed integral gain: F1_approach_dot = -ki_u m11 (u_a - U), "
        "so F1_approach estimates the lumped F1 of (13) (s^2 + k_u s + ki_u: damping k_u/(2 sqrt(ki_u)))",
        kind="gain",
    )
    ki_r: float = _num(
        0.25,
        "1/s^2",
        FORWARD,
        "positive",
        "approach yaw integral gain: F3_approach_dot = -ki_r m33 (r_a - r), "
        "F3_approach estimates the lumped F3 of (33)",
        kind="gain",
    )
    input_lag: float = _num(
        0.3,
        "s",
        FORWARD,
        "positive",
        "in approach, tau_u and tau_r follow their commands with this time constant (integrated like T1, T2, "
        "so tau is continuous across a switch)",
        kind="limit",
    )

    warm_start: bool = field(
        default=False,
        metadata={
            "flag": True,
            "source": FORWARD,
            "doc": (
                "true: the approach's integral action is F1_hat, F3_hat themselves (no F1_approach, F3_approach "
                "state), so the paper's law starts from the lumped terms measured in approach; false: "
                "the F_i_hat are held in approach"
            ),
        },
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        for lo, hi in (("psi_on", "psi_off"), ("e_on", "e_off")):
            if not getattr(self, lo) < getattr(self, hi):
                raise ConfigError(
                    f"forward.{lo} = {getattr(self, lo)!r} must be below forward.{hi} = {getattr(self, hi)!r} "
                    "(the hysteresis between handover and return)"
                )


@dataclass(frozen=True)
class Config:
    """Vehicle model the controller assumes, its gains, its options and the forward supervisor's parameters."""

    vehicle: VehicleParams = field(default_factory=VehicleParams)
    gains: Gains = field(default_factory=Gains)
    options: Options = field(default_factory=Options)
    forward: ForwardParams = field(default_factory=ForwardParams)

    def __post_init__(self) -> None:
        for name, cls in (
            ("vehicle", VehicleParams),
            ("gains", Gains),
            ("options", Options),
            ("forward", ForwardParams),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"{name} must be a {cls.__name__}, got {type(getattr(self, name)).__name__}")
        # What the float32 build needs of every field a Config bakes into the C (Kind.float32).
        problems = [p for f in dataclasses.fields(self) for p in getattr(self, f.name).float32_problems()]
        if problems:
            more = f" (and {len(problems) - 1} more field(s) outside their range)" if len(problems) > 1 else ""
            raise ConfigError(problems[0] + more)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> "Config":
        sections = {"vehicle": VehicleParams, "gains": Gains, "options": Options, "forward": ForwardParams}
        unknown = sorted(set(data) - set(sections))
        if unknown:
            raise ConfigError(f"unknown section(s) {', '.join(unknown)}; allowed: {', '.join(sorted(sections))}")
        return cls(**{k: sec.from_mapping(data.get(k, {})) for k, sec in sections.items()})

    def with_options(self, **changes: Any) -> "Config":
        """A copy with some options replaced (validated again)."""
        return dataclasses.replace(self, options=dataclasses.replace(self.options, **changes))


#: Largest configuration file read: 20 times the largest one the project writes (a tuned.toml, 3.3 KB);
#: a device (/dev/zero) or a file of gigabytes is refused without reading it whole.
MAX_FILE_BYTES = 64 * 1024
#: Most '.' characters on one line. A configuration line needs a few (one key part and a decimal
#: point); tomllib's time and memory grow with the square of a dotted key's depth (measured here:
#: a key of 16,000 parts took 3.5 s, one of 32,000 parts 11 s and 3 GB).
MAX_DOTS_PER_LINE = 128


def _read_toml(p: Path) -> dict[str, Any]:
    """The TOML table of file ``p``, or ConfigError with one line naming the file and what is wrong with it."""
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(f"configuration file {p} does not exist") from None
    except OSError as exc:  # a folder, no permission, ...
        raise ConfigError(f"configuration file {p} cannot be read: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(f"configuration file {p} is larger than {MAX_FILE_BYTES // 1024} KiB: not a configuration")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ConfigError(
            f"configuration file {p} is not UTF-8 text (byte 0x{raw[exc.start]:02x} on line {line}): "
            "a TOML file is UTF-8"
        ) from None
    for n, line in enumerate(text.splitlines(), 1):
        if line.count(".") > MAX_DOTS_PER_LINE:
            raise ConfigError(
                f"configuration file {p}, line {n}: more than {MAX_DOTS_PER_LINE} '.' on one line; "
                "a configuration key has two parts (section.key)"
            )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"configuration file {p} is not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(
            f"configuration file {p} is not a configuration: arrays or tables nested too deeply"
        ) from None
    except ValueError as exc:  # an integer literal beyond Python's 4300 digits
        raise ConfigError(f"configuration file {p} is not usable TOML: {str(exc).split(';')[0]}") from None


def load_config(path: str | Path | None = None, variant: str | None = None, notes: list[str] | None = None) -> Config:
    """Config from a TOML file; the paper's defaults where ``path`` is None or a key is absent.

    ``variant``, where given (a command line's --variant), replaces the file's options.variant.
    Every problem, with the file or with a value in it, is a ConfigError of one line naming
    the file and, where there is one, the field with its allowed range. ``notes``, where given,
    receives what the file says that model (1) cannot (the off-diagonal terms of [vehicle] M, D),
    one line each (the commands print them as warnings).
    """
    if path is None:
        return Config() if variant is None else Config().with_options(variant=variant)
    p = Path(path)
    data = _read_toml(p)
    try:
        cfg = Config.from_mapping(data)
        vehicle = data.get("vehicle")
        if notes is not None and isinstance(vehicle, Mapping):
            notes += [f"{p}: {n}" for n in matrix_fields(vehicle)[1]]
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
    return cfg if variant is None else cfg.with_options(variant=variant)
