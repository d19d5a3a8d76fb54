"""The tuner's settings: training-set size, budget, CMA-ES population and step, objective weights ([tune] table).

Defaults are the ``[tune]`` table of the default campaign spec
(``validation/campaign/default.toml``); a campaign spec given with ``--spec``
may carry a ``[tune]`` table overriding some of them. Every
field is checked on construction and an error names the key, the value and
the allowed range.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from validation.campaign.spec import BASIN_SPEC, CURRENT_SPEC, DEFAULT_SPEC, packaged_spec_text

__all__ = ["SettingsError", "Weights", "TuneSettings", "load_settings"]


class SettingsError(ValueError):
    """A [tune] value is unknown, of the wrong type or out of range."""


def _check(where: str, value: Any, lo: float, hi: float, integer: bool) -> None:
    kind = "an integer" if integer else "a number"
    ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type:
        raise SettingsError(f"{where} = {value!r}: must be {kind} in [{lo:g}, {hi:g}]")
    if not (math.isfinite(value) and lo <= value <= hi):
        raise SettingsError(f"{where} = {value!r}: must be {kind} in [{lo:g}, {hi:g}]")


def _range(lo: float, hi: float, integer: bool = False) -> Any:
    return dataclasses.field(metadata={"range": (lo, hi, integer)})


class _Checked:
    _table = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if "range" in f.metadata:
                lo, hi, integer = f.metadata["range"]
                _check(f"{self._table}.{f.name}", getattr(self, f.name), lo, hi, integer)

    @classmethod
    def _known(cls, data: Mapping[str, Any], extra: tuple[str, ...] = ()) -> None:
        names = {f.name for f in dataclasses.fields(cls)} - set(extra)  # type: ignore[arg-type]
        unknown = sorted(set(data) - names - set(extra))
        if unknown:
            raise SettingsError(
                f"[{cls._table}] has unknown key(s) {', '.join(unknown)}; allowed: "
                f"{', '.join(sorted(names | set(extra)))}"
            )


@dataclass(frozen=True)
class Weights(_Checked):
    """Weights of the objective J (see default.toml for the formula); e RMS terms in m, so weights are in m."""

    _table = "tune.weights"
    tracking: float = _range(0.0, 1e3)  # on e RMS over the last half [m/m]
    log_tracking: float = _range(0.0, 1e3)  # on ln(1 + e RMS last half / tracking_floor) [m]
    tracking_floor: float = _range(1e-6, 10.0)  # [m]
    effort: float = _range(0.0, 1e3)
    chattering_u: float = _range(0.0, 1e4)
    chattering_r: float = _range(0.0, 1e4)
    reversal: float = _range(0.0, 1e6)
    nonconvergence: float = _range(0.0, 1e6)
    nonfinite: float = _range(0.0, 1e6)
    saturation: float = _range(0.0, 1e6)
    saturation_allowed: float = _range(0.0, 1.0)


@dataclass(frozen=True)
class TuneSettings(_Checked):
    """How much the tuner runs, and the objective's weights."""

    _table = "tune"
    training_runs: int = _range(1, 100_000, True)
    validation_runs: int = _range(1, 1_000_000, True)
    validation_seed_offset: int = _range(1, 2**31, True)
    budget: int = _range(1, 1_000_000, True)
    popsize: int = _range(2, 1000, True)
    sigma0: float = _range(1e-3, 1.0)
    weights: Weights = dataclasses.field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.weights, Weights):
            raise SettingsError("[tune.weights] missing")

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], base: "TuneSettings | None" = None) -> "TuneSettings":
        """Settings from a [tune] table; keys it leaves out come from ``base`` (all required without one)."""
        if not isinstance(data, Mapping):
            raise SettingsError(f"[tune] must be a table, got {type(data).__name__}")
        cls._known(data)
        w = data.get("weights", {})
        if not isinstance(w, Mapping):
            raise SettingsError(f"[tune.weights] must be a table, got {type(w).__name__}")
        Weights._known(w)
        top = {k: v for k, v in data.items() if k != "weights"}
        if base is None:
            missing = sorted({f.name for f in dataclasses.fields(cls)} - {"weights"} - set(top))
            missing_w = sorted({f.name for f in dataclasses.fields(Weights)} - set(w))
            if missing or missing_w:
                raise SettingsError(f"[tune] lacks key(s) {', '.join(missing + ['weights.' + m for m in missing_w])}")
            return cls(**top, weights=Weights(**w))
        return dataclasses.replace(base, **top, weights=dataclasses.replace(base.weights, **w))


def _read(path: Path) -> dict:
    p = Path(path)
    if p.name == p.as_posix() and not p.exists() and p.name in (DEFAULT_SPEC, BASIN_SPEC, CURRENT_SPEC):
        return tomllib.loads(packaged_spec_text(p.name))  # the shipped specs by name, as load_spec
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise SettingsError(f"file {path} does not exist") from None
    except OSError as exc:
        raise SettingsError(f"file {path} cannot be read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SettingsError(f"file {path} is not valid TOML: {exc}") from None


def load_settings(spec_path: Path | str | None = None) -> TuneSettings:
    """The default spec's [tune] table, with the [tune] table of the campaign spec ``spec_path`` (if any) over it."""
    base = TuneSettings.from_mapping(tomllib.loads(packaged_spec_text(DEFAULT_SPEC))["tune"])
    if spec_path is None:
        return base
    table = _read(spec_path).get("tune")
    if table is None:
        return base
    try:
        return TuneSettings.from_mapping(table, base)
    except (SettingsError, TypeError) as exc:
        raise SettingsError(f"{spec_path}: {exc}") from None
